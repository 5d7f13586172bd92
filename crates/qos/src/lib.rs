//! Quality of service as factories state it (docs/model.md §5, "QoS"):
//! 3GPP TS 22.104 writes a requirement as a data rate per device, a
//! communication service availability and a survival time; ITU-R M.2410
//! reports the 5th-percentile user rate. Every AGV served by one station
//! shares that station's bandwidth.
//!
//! * [`rates`]: each AGV's rate at one sampling time, from its SE, its
//!   serving station and the scheduler ([`Scheduler::EqualShare`], round
//!   robin with full buffers, or [`Scheduler::Guaranteed`], guaranteed bit
//!   rates admitted first).
//! * [`Station`]: the rate one more AGV would get on a station's cell,
//!   what a QoS planner predicts for each cell it weighs.
//! * [`Runs`]: outage runs of each AGV through a trial (an AGV is in outage
//!   when its rate is below its requirement), with their count, the longest
//!   and those longer than the survival time.
//! * [`nearest_rank`], [`jain`]: the 5th-percentile rate and Jain's fairness
//!   index.
//! * [`TrialQos`]: a trial's QoS per class of AGVs ([`Requirement`]), one
//!   sampling time at a time, into a [`ClassTally`] that adds up over trials
//!   exactly (the 5th percentile from a histogram to the kbit/s).
//!
//! Pure functions of their inputs, no I/O, no allocation per call in
//! [`rates`] beyond the caller's buffers.

mod rates;
mod runs;
mod stats;
mod trial;

pub use rates::{Member, QosError, Scheduler, Station, rates};
pub use runs::{RunTally, Runs};
pub use stats::{jain, nearest_rank, rank};
pub use trial::{Class, ClassTally, Requirement, Tally, TrialQos};
