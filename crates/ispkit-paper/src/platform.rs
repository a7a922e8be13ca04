//! The default platform, built into the program: `scenarios/paper-platform.toml`
//! and the compensator model `ispkit calibrate` identified for it, as they
//! were when the program was built. `ispkit reproduce` runs it from any
//! folder; `ispkit scenario default --paper-platform DIR` writes both files
//! out for editing.

use std::path::Path;

use ispkit_sim::model::ModelFile;
use ispkit_sim::scenario::{CompensatorParams, Scenario};

use crate::PaperError;

/// The platform's scenario file, as shipped.
pub const SCENARIO_TOML: &str = include_str!("../../../scenarios/paper-platform.toml");
/// Its compensator's model file (`[compensator] file`), as shipped.
pub const MODEL_TOML: &str = include_str!("../../../scenarios/paper-platform-model.toml");
/// The scenario's file name.
pub const SCENARIO_FILE: &str = "paper-platform.toml";
/// The model's file name, as the scenario names it.
pub const MODEL_FILE: &str = "paper-platform-model.toml";

/// The default platform with its compensator model inlined (so that it
/// needs no file).
pub fn default_platform() -> Result<Scenario, PaperError> {
    let mut s = Scenario::from_toml(SCENARIO_TOML, Path::new("paper-platform.toml (built in)"))?;
    let m = ModelFile::from_toml(
        MODEL_TOML,
        Path::new("paper-platform-model.toml (built in)"),
    )?;
    s.compensator = CompensatorParams::Curve(m.friction);
    Ok(s)
}

/// Writes the scenario and its model file into `dir` (created if needed);
/// returns the scenario's path.
pub fn write_default_platform(dir: &Path) -> Result<std::path::PathBuf, PaperError> {
    let io =
        |p: &Path, e: std::io::Error| PaperError::Argument(format!("writing {}: {e}", p.display()));
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let scenario = dir.join(SCENARIO_FILE);
    std::fs::write(&scenario, SCENARIO_TOML).map_err(|e| io(&scenario, e))?;
    let model = dir.join(MODEL_FILE);
    std::fs::write(&model, MODEL_TOML).map_err(|e| io(&model, e))?;
    Ok(scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_platform_is_the_shipped_file_with_its_model_inlined() {
        let built_in = default_platform().unwrap();
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios"));
        let shipped = Scenario::read(&root.join(SCENARIO_FILE)).unwrap();
        assert!(
            matches!(&shipped.compensator, CompensatorParams::File(f) if f == Path::new(MODEL_FILE))
        );
        let model = ModelFile::read(&root.join(MODEL_FILE)).unwrap();
        let mut expected = shipped;
        expected.compensator = CompensatorParams::Curve(model.friction);
        assert_eq!(built_in, expected);
    }

    #[test]
    fn written_out_it_reads_back_as_the_built_in_one() {
        let dir = std::env::temp_dir().join(format!("ispkit-platform-{}", std::process::id()));
        let path = write_default_platform(&dir).unwrap();
        let s = Scenario::read(&path).unwrap();
        let f = match &s.compensator {
            CompensatorParams::File(f) => dir.join(f),
            CompensatorParams::Curve(_) => panic!("the file names its model"),
        };
        let m = ModelFile::read(&f).unwrap();
        let mut s = s;
        s.compensator = CompensatorParams::Curve(m.friction);
        assert_eq!(s, default_platform().unwrap());
        std::fs::remove_dir_all(&dir).ok();
    }
}
