//! Puts `memory.x` where the linker finds it, and the recorded input sequence of the QEMU
//! target test where `src/bin/replay.rs` includes it: the file named by the environment
//! variable `DEADZONE_SEQUENCE` (written by `cargo run -p deadzone-ffi --example replay --
//! record FILE`), or an empty one (the replay then says so and fails).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=DEADZONE_SEQUENCE");
    let seq = out.join("sequence.bin");
    match env::var_os("DEADZONE_SEQUENCE") {
        Some(path) => {
            let path = PathBuf::from(path);
            println!("cargo:rerun-if-changed={}", path.display());
            fs::copy(&path, &seq)
                .unwrap_or_else(|e| panic!("DEADZONE_SEQUENCE={}: {e}", path.display()));
        }
        None => fs::write(&seq, []).unwrap(),
    }
}
