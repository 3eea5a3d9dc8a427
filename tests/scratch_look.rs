mod common;
#[test]
#[ignore]
fn look() {
    let d = std::path::Path::new("/tmp/look");
    let _ = std::fs::remove_dir_all(d);
    std::fs::create_dir_all(d).unwrap();
    let rect = common::sweep(d, common::RECT_SPEC);
    let circ = common::sweep(d, common::CIRCLE_SPEC);
    eprintln!("{} {}", rect.display(), circ.display());
}
