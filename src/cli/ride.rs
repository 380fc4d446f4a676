//! `kinshape ride`: the kinetic board over a rocking cycle.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use crate::error::Result;
use crate::io::to_json_pretty;
use crate::output::Output;
use crate::report::plots::{line_plot, Series};
use crate::ride::{read_ride, ride};

const AFTER: &str =
    "A ride file names the board and user masses, the friction, a loads CSV (one column per
wheel, e.g. Wii Balance Boards at 50 Hz), and the wheels (shape, plate, load column, the
angle the reset spring returns it to). A wheel engages when its load rises above
`engage_above` while the board rolls; it rolls at the board's speed until its radial edge
meets the ground (the rollers take over) or its load falls; between engagements the board
coasts on its rollers against friction.

Writes DIR/ride.csv (t s, x m, v m/s, a m/s², phase), DIR/summary.json (distance, mean
speed, each engagement's start, end, peak acceleration and speed gain) and x/v/a plots.

Example:
  kinshape ride problems/board_ride.json -o out/ride";

/// Simulate the kinetic board over measured loads.
#[derive(Debug, Args)]
#[command(after_long_help = AFTER, after_help = "See --help for the file and outputs.")]
pub struct RideArgs {
    /// Ride file (JSON)
    problem: PathBuf,
    /// Output folder
    #[arg(short, long, value_name = "DIR", default_value = "out/ride")]
    output: PathBuf,
    /// Print the summary as JSON
    #[arg(long)]
    json: bool,
    /// Write into an output folder that already has files
    #[arg(long)]
    force: bool,
}

pub(crate) fn run(args: RideArgs) -> Result<()> {
    let (spec, wheels) = read_ride(&args.problem)?;
    let mut output = Output::folder(&args.output, args.force)?;
    let (rows, summary) = ride(&spec, &wheels)?;
    let mut csv = String::from("t,x,v,a,phase\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{:.6},{:.6},{:.6},{:.6},{}",
            r.t, r.x, r.v, r.a, r.phase
        );
    }
    let channel =
        |f: fn(&crate::ride::RideRow) -> f64| rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>();
    let plots = [
        ("x.svg", "travel", "x (m)", channel(|r| r.x)),
        ("v.svg", "speed", "v (m/s)", channel(|r| r.v)),
        ("a.svg", "acceleration", "a (m/s²)", channel(|r| r.a)),
    ];
    let mut figures = Vec::new();
    for (name, title, unit, points) in plots {
        figures.push((
            name,
            line_plot(
                &format!("{}: {title}", spec.name),
                "t (s)",
                unit,
                &[Series {
                    label: "board",
                    points,
                    dashed: false,
                }],
            )?,
        ));
    }
    output.add("ride.csv", csv);
    output.add("summary.json", to_json_pretty(&summary)?);
    for (name, svg) in figures {
        output.add(name, svg);
    }
    output.publish()?;
    if args.json {
        println!("{}", to_json_pretty(&summary)?);
        return Ok(());
    }
    println!(
        "{}: {:.3} m in {:.2} s (mean {:.3} m/s)",
        summary.name, summary.distance_m, spec.duration, summary.mean_speed_m_s
    );
    for e in &summary.engagements {
        println!(
            "  {:<6} engaged {:.2}–{:.2} s, peak |a| {:.3} m/s², speed gain {:+.3} m/s",
            e.wheel, e.t_start, e.t_end, e.peak_a, e.speed_gain
        );
    }
    println!(
        "wrote {}/ride.csv, summary.json, x.svg, v.svg, a.svg",
        args.output.display()
    );
    Ok(())
}
