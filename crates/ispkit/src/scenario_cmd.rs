//! `ispkit scenario`: the default scenario and validation of scenario files.

use std::path::PathBuf;

use clap::Subcommand;
use ispkit_sim::scenario::Scenario;

/// What to do with scenarios.
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// Print the default scenario (every key, with its default value), or
    /// with --paper-platform DIR write the built-in paper platform and its
    /// compensator model into DIR for editing.
    ///
    /// Example: ispkit scenario default > my-platform.toml
    Default {
        /// Write the paper platform (the one `ispkit reproduce` runs) and its
        /// model file into this folder instead.
        #[arg(long, value_name = "DIR")]
        paper_platform: Option<PathBuf>,
    },
    /// Validate a scenario file: exit 0 if it is valid, else 2 with the key
    /// path and the accepted range.
    ///
    /// Example: ispkit scenario check scenarios/cb1-pa.toml
    Check {
        /// The scenario (TOML).
        file: PathBuf,
    },
    /// Print the JSON Schema of scenario files (types, defaults, descriptions).
    ///
    /// Example: ispkit scenario schema > scenario.schema.json
    Schema,
    /// Print every scenario key with its type, default, accepted range and
    /// description (units included), generated from the code.
    ///
    /// Example: ispkit scenario keys --markdown > docs/scenario.md
    Keys {
        /// Markdown tables, one per TOML table (the text of docs/scenario.md).
        #[arg(long)]
        markdown: bool,
    },
}

/// Runs a scenario command.
pub fn run(cmd: &ScenarioCommand) -> anyhow::Result<()> {
    match cmd {
        ScenarioCommand::Default { paper_platform } => {
            match paper_platform {
                Some(dir) => {
                    use ispkit_paper::platform::{
                        MODEL_FILE, MODEL_TOML, SCENARIO_FILE, SCENARIO_TOML,
                    };
                    // Whole, and never over files ispkit did not write.
                    let names = [SCENARIO_FILE, MODEL_FILE].map(String::from);
                    let out = crate::out_path::OutDir::open(dir, "scenario", None, &names)?;
                    out.write(MODEL_FILE, MODEL_TOML)?;
                    out.write(SCENARIO_FILE, SCENARIO_TOML)?;
                    out.finish()?;
                    crate::status!(
                        "wrote {} and {}",
                        dir.join(SCENARIO_FILE).display(),
                        dir.join(MODEL_FILE).display()
                    );
                }
                None => crate::out!("{}", Scenario::default().to_toml()?)?,
            }
            Ok(())
        }
        ScenarioCommand::Keys { markdown } => {
            let reference = crate::scenario_keys::Reference::generate()?;
            if *markdown {
                crate::out!("{}", reference.to_markdown())?;
            } else {
                crate::out!("{}", reference.to_text())?;
            }
            Ok(())
        }
        ScenarioCommand::Schema => {
            let schema = schemars::schema_for!(Scenario);
            crate::outln!("{}", serde_json::to_string_pretty(&schema)?)?;
            Ok(())
        }
        ScenarioCommand::Check { file } => {
            let e = crate::run::load(file, None)?;
            crate::outln!(
                "{}: valid ({} periods of {} s, {} experiment(s))",
                file.display(),
                e.periods(),
                e.scenario().timing.ts,
                e.scenario().experiments.count
            )?;
            Ok(())
        }
    }
}
