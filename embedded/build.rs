//! Puts `memory.x` where the linker finds it, and the recorded sequences of the QEMU target
//! tests where the replays include them: the files named by the environment variables
//! `DEADZONE_SEQUENCE` (states, for `src/bin/replay.rs`; written by `cargo run -p
//! deadzone-ffi --example replay -- record FILE`) and `DEADZONE_COUNTS` (encoder counts, for
//! `src/bin/replay_counts.rs`; `… -- record-counts FILE`) and `DEADZONE_COUNTS_EKF` (encoder
//! counts of the run with the Kalman filter, for `src/bin/replay_ekf.rs`; `… --
//! record-counts-ekf FILE`), or empty ones (the replay then
//! says so and fails).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    for (var, file) in [
        ("DEADZONE_SEQUENCE", "sequence.bin"),
        ("DEADZONE_COUNTS", "counts.bin"),
        ("DEADZONE_COUNTS_EKF", "counts_ekf.bin"),
    ] {
        println!("cargo:rerun-if-env-changed={var}");
        let seq = out.join(file);
        match env::var_os(var) {
            Some(path) => {
                let path = PathBuf::from(path);
                println!("cargo:rerun-if-changed={}", path.display());
                fs::copy(&path, &seq).unwrap_or_else(|e| panic!("{var}={}: {e}", path.display()));
            }
            None => fs::write(&seq, []).unwrap(),
        }
    }
}
