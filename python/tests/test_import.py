"""cdpr.import_robot: every file of tests/fixtures/robots/ (copies of shared/robots/)
imports, or is refused with a ValueError naming the element; its anchors, attachments,
mass and bounds equal the file's, read here with Python's own XML parser; its spec plans."""

import tomllib
import xml.etree.ElementTree as ET

import pytest

import cdpr
from conftest import REPO

ROBOTS = REPO / "tests/fixtures/robots"
FILES = sorted(ROBOTS.glob("caspr/*_cables.xml")) + sorted(ROBOTS.glob("wirex/*.wcrfx"))
REFUSED = {
    "FAST_cables.xml": '<cable_set id="original">: 6 cables cannot hold a 3r3t platform',
    "NIST_RoboCrane_cables.xml": '<cable_set id="original">: 6 cables cannot hold a 3r3t platform',
    "HRPCables.wcrfx": '<chain id="1">: no maximum tension',
}


def vec(text):
    return [float(t) for t in text.split()]


def caspr(path):
    """(mass, anchors, attachments relative to the centre of mass, bounds, (min, max))."""
    body = ET.parse(str(path).replace("_cables", "_bodies")).getroot().find("links/link_rigid")
    mass = float(body.find("physical/mass").text)
    com = vec(body.find("physical/com_location").text)
    joint = body.find("joint")
    lo, hi = vec(joint.get("q_min")), vec(joint.get("q_max"))
    bounds = [(lo[i] + com[i], hi[i] + com[i]) for i in range(3)]
    root = ET.parse(path).getroot()
    cs = next(s for s in root.findall("cable_set") if s.get("id") == root.get("default_cable_set"))
    anchors, attach, tau = [], [], []
    for c in cs:
        tau.append((float(c.find("properties/force_min").text), float(c.find("properties/force_max").text)))
        for a in c.find("attachments"):
            loc = vec(a.find("location").text)
            if a.find("link").text.strip() == "0":
                anchors.append(loc)
            elif c.get("attachment_reference") == "com":
                attach.append(loc)
            else:
                attach.append([loc[i] - com[i] for i in range(3)])
    return mass, anchors, attach, bounds, tau


def wirex(path):
    root = ET.parse(path).getroot()
    robot = root.find("robot")
    chains = robot.findall("geometry/chain")
    pt = lambda e: [float(e.get(k)) for k in "xyz"]
    anchors = [pt(c.find("base")) for c in chains]
    plat = [pt(c.find("platform")) for c in chains]
    platform = robot.find("platform")
    cog = pt(platform.find("centerofgravity"))
    inside = all(min(p[i] for p in plat) <= cog[i] <= max(p[i] for p in plat) for i in range(3))
    p = cog if inside else [0.0, 0.0, 0.0]
    app = robot.find("application")
    if app is not None:
        tau = (float(app.get("min_cable_load")), float(app.get("max_cable_load")))
    else:
        tau = (float(root.find("cable").get("minimum_load")), float(root.find("winch/cable").get("f_max")))
    attach = [[b[i] - p[i] for i in range(3)] for b in plat]
    return float(platform.get("mass")), anchors, attach, None, [tau] * len(chains)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_every_robot_file_imports(path):
    if path.name in REFUSED:
        with pytest.raises(ValueError, match=REFUSED[path.name].replace("(", r"\(")):
            cdpr.import_robot(path)
        return
    text = cdpr.import_robot(path, name="imported")
    spec = tomllib.loads(text)
    mass, anchors, attach, bounds, tau = (caspr if path.suffix == ".xml" else wirex)(path)
    assert spec["robot"]["mass"] == mass
    d = 2 if spec["robot"]["kind"] == "1r2t" else 3
    assert [c["anchor"] for c in spec["cables"]] == [a[:d] for a in anchors]
    assert [c["attach"] for c in spec["cables"]] == [b[:d] for b in attach]
    got = [(c.get("tau_min", spec["cable"]["tau_min"]), c.get("tau_max", spec["cable"]["tau_max"])) for c in spec["cables"]]
    assert got == tau
    if bounds:
        assert [(spec["grid"][a]["start"], spec["grid"][a]["stop"]) for a in "xyz"] == bounds
    plan = cdpr.Spec(text, "imported.toml").plan()
    assert plan["jobs"] == 1 and plan["poses"] > 0
