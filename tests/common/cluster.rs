//! A real single-node Slurm (tests/slurm/cluster.sh) for the `real_slurm_*` tests, and
//! lake summaries through the parquet crate over the files readers use (superseded parts
//! of an interrupted compaction excluded).
use super::ok_env;
use arrow::array::AsArray;
use arrow::datatypes::{Float64Type, UInt64Type};
use cdpr::lake::LakeDir;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

/// `cdpr status LAKE --json` parsed.
pub fn status_json(lake: &Path, env: &[(&str, &str)]) -> serde_json::Value {
    let out = ok_env(&["status", lake.to_str().unwrap(), "--json"], env);
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("status --json: {e}\n{out}"))
}

/// What the tests compare before and after: per table row counts, the sum of `area`,
/// the sorted job ids, and the number of pose rows per job.
#[derive(Debug, PartialEq)]
pub struct Summary {
    pub jobs_rows: u64,
    pub sum_area: f64,
    pub job_ids: Vec<u64>,
    pub poses_rows: u64,
    pub poses_per_job: BTreeMap<u64, u64>,
}

fn read_u64_f64(path: &Path, cols: &[&str], mut f: impl FnMut(u64, Option<f64>)) {
    let file = std::fs::File::open(path).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let schema = b.schema().clone();
    let idx: Vec<usize> = cols.iter().map(|c| schema.index_of(c).unwrap()).collect();
    for rb in b.build().unwrap() {
        let rb = rb.unwrap();
        let ids = rb.column(idx[0]).as_primitive::<UInt64Type>();
        let vals = idx
            .get(1)
            .map(|i| rb.column(*i).as_primitive::<Float64Type>());
        for r in 0..rb.num_rows() {
            f(ids.value(r), vals.map(|v| v.value(r)));
        }
    }
}

/// The [`Summary`] of a lake folder, over the files `LakeDir` lists.
pub fn summary(root: &Path) -> Summary {
    let lake = LakeDir {
        root: root.to_path_buf(),
    };
    let mut s = Summary {
        jobs_rows: 0,
        sum_area: 0.0,
        job_ids: Vec::new(),
        poses_rows: 0,
        poses_per_job: BTreeMap::new(),
    };
    for p in lake.jobs_parts().unwrap() {
        read_u64_f64(&p, &["job_id", "area"], |id, a| {
            s.jobs_rows += 1;
            s.sum_area += a.unwrap();
            s.job_ids.push(id);
        });
    }
    for p in lake.poses_parts().unwrap() {
        read_u64_f64(&p, &["job_id"], |id, _| {
            s.poses_rows += 1;
            *s.poses_per_job.entry(id).or_default() += 1;
        });
    }
    s.job_ids.sort();
    s
}

/// A running single-node Slurm: the environment to give sbatch, squeue and cdpr.
pub struct Cluster {
    pub slurm_conf: String,
}

impl Cluster {
    pub fn env(&self) -> Vec<(&str, &str)> {
        vec![("SLURM_CONF", self.slurm_conf.as_str())]
    }
    /// Runs a Slurm client command (squeue, scancel, scontrol) against this cluster.
    pub fn run(&self, prog: &str, args: &[&str]) -> String {
        let o = Command::new(prog)
            .args(args)
            .env("SLURM_CONF", &self.slurm_conf)
            .output()
            .unwrap_or_else(|e| panic!("{prog}: {e}"));
        assert!(
            o.status.success(),
            "{prog} {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    }
    /// Waits until Slurm has no pending or running task of job `id`.
    pub fn wait_done(&self, id: &str, timeout: Duration, logs: &Path) {
        let t0 = Instant::now();
        loop {
            let q = self.run("squeue", &["-h", "-j", id, "-o", "%i %T"]);
            if q.trim().is_empty() {
                return;
            }
            if t0.elapsed() > timeout {
                panic!(
                    "job {id} still queued after {timeout:?}:\n{q}\nlogs:\n{}",
                    read_logs(logs)
                );
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }
}

/// The contents of every log file of a folder.
pub fn read_logs(dir: &Path) -> String {
    let mut s = String::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        let mut v: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
        v.sort();
        for p in v {
            s.push_str(&format!(
                "== {}\n{}\n",
                p.display(),
                std::fs::read_to_string(&p).unwrap_or_default()
            ));
        }
    }
    s
}

static CLUSTER: OnceLock<Cluster> = OnceLock::new();
static CLUSTER_DIR: OnceLock<PathBuf> = OnceLock::new();
static SERIAL: Mutex<()> = Mutex::new(());

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh")
}

unsafe extern "C" {
    fn atexit(cb: extern "C" fn()) -> std::ffi::c_int;
}

extern "C" fn stop_cluster() {
    if let Some(dir) = CLUSTER_DIR.get() {
        let _ = Command::new(script())
            .arg("stop")
            .env("CDPR_SLURM_DIR", dir)
            .status();
        let _ = std::fs::remove_dir_all(dir);
    }
}

fn free_port_pair() -> u16 {
    use std::net::TcpListener;
    for _ in 0..200 {
        let Ok(l) = TcpListener::bind("127.0.0.1:0") else {
            continue;
        };
        let p = l.local_addr().unwrap().port();
        if p < 65535 && TcpListener::bind(("127.0.0.1", p + 1)).is_ok() {
            return p;
        }
    }
    panic!("no two free consecutive TCP ports on 127.0.0.1");
}

/// The test process's cluster (started on first use, stopped at exit by PID through
/// `cluster.sh stop`), and a guard that runs the cluster tests one at a time. Panics when
/// Slurm is not installed: the `real_slurm_*` tests are `#[ignore]`d, and `.ci/run` runs
/// them only where Slurm is (and fails under CI=true where it is not).
pub fn cluster() -> (&'static Cluster, MutexGuard<'static, ()>) {
    let guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let c = CLUSTER.get_or_init(|| {
        let have = Command::new("sbatch").arg("--version").output().is_ok();
        assert!(
            have,
            "sbatch not found: this test needs Slurm (as root on Debian: apt-get install -y \
             slurm-wlm munge; .ci/run does it)"
        );
        let dir = PathBuf::from(format!("/tmp/cdpr-slurm-test-{}", std::process::id()));
        let port = free_port_pair();
        CLUSTER_DIR.set(dir.clone()).unwrap();
        // SAFETY: registers a plain `extern "C"` function with the C runtime.
        unsafe {
            atexit(stop_cluster);
        }
        let o = Command::new(script())
            .arg("start")
            .env("CDPR_SLURM_DIR", &dir)
            .env("CDPR_SLURM_PORT", port.to_string())
            .output()
            .expect("run tests/slurm/cluster.sh");
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "cluster.sh start failed:\n{out}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let conf = out
            .lines()
            .find_map(|l| l.strip_prefix("export SLURM_CONF="))
            .expect("cluster.sh prints SLURM_CONF")
            .to_string();
        Cluster { slurm_conf: conf }
    });
    (c, guard)
}

/// A copy of the cdpr binary in `dir` (the tasks run it; a rebuild during the test cannot
/// swap it), as a string path.
pub fn private_bin(dir: &Path) -> String {
    let p = dir.join("cdpr-bin");
    // Copied by a child process, so no write handle to the new executable is ever
    // inherited by processes other test threads fork (ETXTBSY when a task execs it).
    let ok = Command::new("cp")
        .arg(super::bin())
        .arg(&p)
        .status()
        .expect("run cp");
    assert!(ok.success(), "copy the cdpr binary");
    p.to_string_lossy().into_owned()
}
