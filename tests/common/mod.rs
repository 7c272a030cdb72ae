//! What the integration tests share.

use std::process::Command;

/// The built binary, with `XDG_CONFIG_HOME` pointing at a folder that holds no presets, so a
/// user's saved presets never change what a test sees.
pub fn binary() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rubscope"));
    c.env(
        "XDG_CONFIG_HOME",
        std::env::temp_dir().join("rubscope-test-no-config"),
    );
    c
}
