//! What several CLI test binaries share: where the repository is and which Python runs the
//! independent test peers. Each test binary uses a part of it.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The Python of the test peers: `TORSO_PYTHON`, else `.venv` (which `./test.sh` makes with
/// everything in `scripts/requirements-test.txt`). `peers` names what the caller needs from it.
pub fn python(peers: &str) -> PathBuf {
    if let Some(p) = std::env::var_os("TORSO_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = repo().join(".venv/bin/python");
    assert!(
        venv.exists(),
        "the Python test peers ({peers}) are missing: run ./test.sh (it makes .venv) or set TORSO_PYTHON"
    );
    venv
}
