//! `qosnav simulate`: the run itself is the library's
//! ([`qosnav::simulate`]), which `qosnav merge` and `cargo xtask merge` share;
//! here only what is said to the user.

use qosnav::simulate::{self, Done};
use qosnav::{Error, output};

pub use qosnav::simulate::Args;

pub fn run(args: &Args) -> Result<(), Error> {
    let ran = simulate::run(args)?;
    super::warn(&ran.plan_failures);
    match ran.done {
        Done::Shard(done) => output::stderr_line(done),
        Done::Whole { wrote: true, .. } => {}
        Done::Whole {
            summary: s,
            wrote: false,
        } => output::stdout(|w| {
            writeln!(
                w,
                "{}: {} trials, mean SE {:.4} bit/s/Hz, {} tasks finished, {} abandoned, violations (4f) {} (4g) {}, at sub-steps (4f) {} (4g) {}, closest AGVs {:.3} m",
                s.method,
                s.trials,
                s.mean_se_bps_hz,
                s.tasks_finished,
                s.tasks_abandoned,
                s.obstacle_violations,
                s.agv_violations,
                s.obstacle_violations_substep,
                s.agv_violations_substep,
                s.min_agv_distance_m
            )
        })?,
    }
    Ok(())
}
