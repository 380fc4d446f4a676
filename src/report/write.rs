//! Writing a run's files: trajectory.csv, summary.json and the plots.

use std::fmt::Write as _;
use std::path::Path;

use super::plots::{line_plot, Series};
use super::trajectory::{Row, SimOutput};
use crate::error::{Error, Result};
use crate::io::{to_json_pretty, write_atomic};

/// Column names of trajectory.csv, in order.
pub const COLUMNS: &str = "t,theta,x,v,a,a_eq22,phi,omega,rate,kinetic,potential,work_applied,work_friction,energy_balance";

/// The CSV text of a trajectory.
pub fn trajectory_csv(rows: &[Row]) -> String {
    let mut out = String::with_capacity(rows.len() * 200);
    out.push_str(COLUMNS);
    out.push('\n');
    for r in rows {
        let values = [
            r.t,
            r.theta,
            r.x,
            r.v,
            r.a,
            r.a_eq22,
            r.phi,
            r.omega,
            r.rate,
            r.kinetic,
            r.potential,
            r.work_applied,
            r.work_friction,
            r.energy_balance,
        ];
        let line: Vec<String> = values.iter().map(|v| format!("{v:.12e}")).collect();
        let _ = writeln!(out, "{}", line.join(","));
    }
    out
}

/// Make an output folder: refuse one that already holds files unless `force`.
pub fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        let busy = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir.display(), &e))?
            .next()
            .is_some();
        if busy && !force {
            return Err(Error::input(dir.display().to_string(), "", "output folder exists and is not empty; choose another with -o or pass --force to overwrite its files"));
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), &e))
}

/// The plots of x, v, a and θ against t, as (file name, SVG).
pub fn plots(out: &SimOutput) -> Result<Vec<(&'static str, String)>> {
    let channel = |f: fn(&Row) -> f64| out.rows.iter().map(|r| (r.t, f(r))).collect::<Vec<_>>();
    let model = format!("{:?} model", out.summary.model).to_lowercase();
    let one = |title: &str, unit: &str, f: fn(&Row) -> f64| {
        line_plot(
            &format!("{} — {title}", out.summary.name),
            "t (s)",
            unit,
            &[Series {
                label: &model,
                points: channel(f),
                dashed: false,
            }],
        )
    };
    Ok(vec![
        ("x.svg", one("travel", "x (m)", |r| r.x)?),
        ("v.svg", one("velocity", "v (m/s)", |r| r.v)?),
        ("a.svg", one("acceleration", "a (m/s²)", |r| r.a)?),
        ("theta.svg", one("contact angle", "θ (rad)", |r| r.theta)?),
    ])
}

/// Write trajectory.csv, summary.json and the plots into `dir`.
pub fn write_simulation(dir: &Path, out: &SimOutput) -> Result<()> {
    let summary = to_json_pretty(&out.summary)?;
    let figures = plots(out)?;
    write_atomic(
        &dir.join("trajectory.csv"),
        trajectory_csv(&out.rows).as_bytes(),
    )?;
    write_atomic(&dir.join("summary.json"), summary.as_bytes())?;
    for (name, svg) in figures {
        write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    Ok(())
}
