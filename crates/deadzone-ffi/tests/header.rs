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

/// The header compiles as C89 (no `//` comments) and as C++, included twice (the linkage
/// block closed where it is opened), with every warning an error. Skipped, saying so, where
/// no C compiler is installed.
#[test]
fn the_header_compiles_as_c89_and_as_cpp_included_twice() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = std::env::temp_dir().join(format!("dz-header-{}.c", std::process::id()));
    std::fs::write(
        &src,
        "#include \"deadzone.h\"\n#include \"deadzone.h\"\n\
         int main(void) { DzConfigF64 c = dz_f64_default_config(); return (int)c.rho; }\n",
    )
    .unwrap();
    let compile = |compiler: &str, lang: &str, std: &str| {
        std::process::Command::new(compiler)
            .args([
                "-x",
                lang,
                std,
                "-Wall",
                "-Wextra",
                "-Werror",
                "-fsyntax-only",
                "-I",
            ])
            .arg(dir.join("include"))
            .arg(&src)
            .output()
    };
    for (compiler, lang, std) in [("cc", "c", "-std=c89"), ("c++", "c++", "-std=c++11")] {
        match compile(compiler, lang, std) {
            Err(e) => eprintln!("skipped {compiler} {std}: {e}"),
            Ok(o) => assert!(
                o.status.success(),
                "{compiler} {std}: {}",
                String::from_utf8_lossy(&o.stderr)
            ),
        }
    }
    let _ = std::fs::remove_file(&src);
}
