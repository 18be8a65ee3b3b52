//! Which trained problem wrote a weights file, so that a file given to the wrong command is
//! named for what it is instead of failing on a missing metadata key.

use std::path::Path;

use fnav_learning::checkpoint::CheckpointInfo;

use crate::Result;

/// Which trained problem wrote the file of `info`: its `task` tag (`global`, `frontier`), or
/// `local` for `train local` files (they carry `data_config` and no tag).
pub fn kind_of(info: &CheckpointInfo) -> Option<&str> {
    match info.extra.get("task") {
        Some(t) => Some(t.as_str()),
        None if info.extra.contains_key("data_config") => Some("local"),
        None => None,
    }
}

/// Fails with a message naming both kinds when `path` holds another problem's policy (a
/// frontier or local policy given where a polar one is read, and so on).
pub fn expect_kind(path: &Path, info: &CheckpointInfo, want: &str) -> Result<()> {
    match kind_of(info) {
        Some(k) if k != want => Err(crate::Error::Msg(format!(
            "{}: this is a `train {k}` policy, not a `train {want}` one",
            path.display()
        ))),
        _ => Ok(()),
    }
}
