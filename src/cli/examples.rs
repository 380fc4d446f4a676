//! `kinshape example-data`: the synthetic measurement files in problems/data/.

use std::path::PathBuf;

use clap::Args;

use crate::error::Result;
use crate::output::Output;

const AFTER: &str = "Writes, from documented synthetic models (no external data; see problems/data/README.md):
  wii_board.csv    t (s), back_N, front_N: Wii Balance Board loads, 50 Hz, 5 N steps, 800 N user rocking every 2.6 s
  gems_stance.csv  t (s), fv (N): one 0.6 s stance of a 75 kg walker, double hump peaking ≈ 1.1 body weight, 100 Hz
  ks1_motion.csv   t (s), x (m), v (m/s), a (m/s²): the KS1 platform simulated (exact model) at 120 Hz with
                   0.5 mm marker noise; v and a by a zero-phase first-order Butterworth at 10 Hz, as the paper

Examples:
  kinshape example-data -o my_data                 # a new folder
  kinshape example-data -o problems/data --force   # regenerate the shipped files
  kinshape example-data --cohort 40 -o cohort       # 40 people × 2 sides for kinshape batch
  kinshape example-data --cohort 40 --format c3d -o cohort-c3d   # the same walks as C3D files

The cohort (--cohort N): masses 50–110 kg, target belt speeds 0.20–0.30 m/s, one person in three
hemiparetic (that side: peaks 20 % lower, stance 15 % longer, 80 % of the speed); each recording
is 100 Hz, 0.3 s off the plate then four steps (0.6 s stance ± 3 %, 1.1 s cycle), ±5 N noise.
--format c3d writes one recordings/<id>.c3d per person instead: an instrumented split-belt
treadmill, force plate 1 under the left foot and 2 under the right (type 2, Fz at 0.5 N per unit),
with Foot Strike/Foot Off events (context Left/Right); --format mot one recordings/<id>.mot
(ground_force_vy the right foot's, 1_ground_force_vy the left's). The samples are the CSV's.";

/// Write the example measurement files.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the files and their models.")]
pub struct ExampleArgs {
    /// Output folder
    #[arg(short, long, value_name = "DIR", default_value = "problems/data")]
    output: PathBuf,
    /// Folder with paper_ks1.json
    #[arg(long, value_name = "DIR", default_value = "problems")]
    problems: PathBuf,
    /// Instead: a synthetic cohort of N people (manifest.csv and one walk
    /// recording per person and side) for `kinshape batch`
    #[arg(long, value_name = "N")]
    cohort: Option<usize>,
    /// The cohort's recordings as CSV files (one per person and side), C3D
    /// files (two force plates, gait events) or OpenSim .mot files (one
    /// per person)
    #[arg(long, value_enum, default_value = "csv", requires = "cohort")]
    format: CohortFormat,
    /// Write into an output folder that already has files (the shipped
    /// problems/data holds them: regenerating it needs --force)
    #[arg(long)]
    force: bool,
}

/// A cohort recording's format.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum CohortFormat {
    Csv,
    C3d,
    Mot,
}

impl From<CohortFormat> for crate::recording::Format {
    fn from(f: CohortFormat) -> Self {
        match f {
            CohortFormat::Csv => crate::recording::Format::Csv,
            CohortFormat::C3d => crate::recording::Format::C3d,
            CohortFormat::Mot => crate::recording::Format::Mot,
        }
    }
}

pub(crate) fn run(args: ExampleArgs) -> Result<()> {
    let mut output = Output::folder(&args.output, args.force)?;
    let names = match args.cohort {
        Some(n) => crate::examples::write_cohort(&mut output, n, args.format.into())
            .map_err(super::arguments::with_flags::<ExampleArgs>)?,
        None => crate::examples::write_examples(&mut output, &args.problems)?,
    };
    output.publish()?;
    for name in names {
        println!("wrote {}/{name}", args.output.display());
    }
    Ok(())
}
