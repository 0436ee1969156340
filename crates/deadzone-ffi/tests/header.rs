//! `include/deadzone.h` is what cbindgen generates from `src/lib.rs` now, made C89
//! ([`c89_enums`]): a C program never compiles against a stale header. `DEADZONE_BLESS=1
//! cargo test -p deadzone-ffi --test header` rewrites it after a change of the interface.

use std::path::Path;

/// cbindgen's header with the comma after each enum's last enumerator removed: cbindgen
/// writes one after every enumerator and has no option against it, and C89 does not allow
/// it (`-std=c89 -pedantic`: "comma at end of enumerator list"). The last enumerator is the
/// last line before an enum's closing `} Name;` that is not a comment.
fn c89_enums(header: &str) -> String {
    let mut lines: Vec<String> = header.lines().map(str::to_owned).collect();
    let mut in_enum = false;
    let mut last = None;
    for i in 0..lines.len() {
        let line = lines[i].trim();
        if line.starts_with("typedef enum") || line.starts_with("enum ") {
            in_enum = line.ends_with('{');
            last = None;
        } else if in_enum && line.starts_with('}') {
            if let Some(k) = last {
                let l: &mut String = &mut lines[k];
                l.truncate(l.trim_end().trim_end_matches(',').len());
            }
            in_enum = false;
        } else if in_enum && line.ends_with(',') && !line.starts_with('*') {
            last = Some(i);
        }
    }
    let mut out = lines.join("\n");
    if header.ends_with('\n') {
        out.push('\n');
    }
    out
}

#[test]
fn c89_enums_drops_the_last_comma_only() {
    let generated = "typedef enum {\n  /*\n   One, two.\n   */\n  A = 0,\n  B = 1,\n} E;\nint f(int a,\n      int b);\n";
    assert_eq!(
        c89_enums(generated),
        "typedef enum {\n  /*\n   One, two.\n   */\n  A = 0,\n  B = 1\n} E;\nint f(int a,\n      int b);\n"
    );
}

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
    let generated = c89_enums(&String::from_utf8(generated).unwrap());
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

/// The header compiles as C89 with `-pedantic` (no `//` comments, no comma after an enum's
/// last enumerator), as C99 and as C++, included twice (the linkage block closed where it is
/// opened), with every warning an error. Skipped, saying so, where no C compiler is
/// installed.
#[test]
fn the_header_compiles_as_c89_and_as_cpp_included_twice() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    // In a folder of its own: `#include "deadzone.h"` looks beside the source first, where a
    // stray deadzone.h (in the shared temp folder) would stand in for the header.
    let tmp = std::env::temp_dir().join(format!("dz-header-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let src = tmp.join("main.c");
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
                "-pedantic",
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
    for (compiler, lang, std) in [
        ("cc", "c", "-std=c89"),
        ("cc", "c", "-std=c99"),
        ("c++", "c++", "-std=c++11"),
    ] {
        match compile(compiler, lang, std) {
            Err(e) => eprintln!("skipped {compiler} {std}: {e}"),
            Ok(o) => assert!(
                o.status.success(),
                "{compiler} {std}: {}",
                String::from_utf8_lossy(&o.stderr)
            ),
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
