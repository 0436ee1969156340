//! `include/deadzone.h` is what cbindgen generates from `src/lib.rs` now: a C program never
//! compiles against a stale header. `DEADZONE_BLESS=1 cargo test -p deadzone-ffi --test
//! header` rewrites it after a change of the interface.

use std::path::Path;

#[test]
fn the_committed_header_is_the_generated_one() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses src/lib.rs")
        .write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = dir.join("include/deadzone.h");
    if std::env::var_os("DEADZONE_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} differs from what cbindgen generates from src/lib.rs; run \
         DEADZONE_BLESS=1 cargo test -p deadzone-ffi --test header and commit it",
        path.display()
    );
}
