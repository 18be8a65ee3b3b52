//! Every shipped `configs/` file loads and validates with the loader its command uses.

use std::path::Path;

use fnav_agents::RunConfig;
use fnav_agents::frontier::FrontierTrainConfig;
use fnav_agents::global::GlobalTrainConfig;
use fnav_agents::local::TrainLocalConfig;

#[test]
fn every_shipped_config_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let loaded = if name.starts_with("global_") {
            GlobalTrainConfig::load(&path).map(|_| ())
        } else if name.starts_with("local_") {
            TrainLocalConfig::load(&path).map(|_| ())
        } else if name.starts_with("frontier") {
            FrontierTrainConfig::load(&path).map(|_| ())
        } else {
            panic!("{name}: no loader for this config")
        };
        loaded.unwrap_or_else(|e| panic!("{name}: {e}: {:?}", std::error::Error::source(&e)));
        seen += 1;
    }
    assert!(seen >= 10, "only {seen} configs in {}", dir.display());
}
