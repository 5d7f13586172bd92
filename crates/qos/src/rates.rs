//! Each AGV's rate on its station's shared cell (docs/model.md §5, "QoS").

/// How a station shares its bandwidth B among the N_b AGVs it serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheduler {
    /// Round robin with full buffers: every AGV gets 1/N_b of the time,
    /// r_i = B / N_b · SE_i.
    EqualShare,
    /// Guaranteed bit rate first: AGV i needs the time share
    /// d_i = R_i / (B · SE_i); the station admits its AGVs in increasing d_i
    /// (ties by AGV index) while the admitted shares sum to at most 1; the
    /// leftover L = 1 − Σ admitted d_i is shared equally by all N_b AGVs, so
    /// an admitted AGV gets R_i + L / N_b · B · SE_i and any other
    /// L / N_b · B · SE_i.
    Guaranteed,
}

/// Inputs [`rates`] cannot use.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum QosError {
    #[error("{what}: {got} values for {agvs} AGVs")]
    Length {
        what: &'static str,
        got: usize,
        agvs: usize,
    },
    #[error("AGV {agv}: {what} must be finite and not negative, got {got}")]
    Value {
        agv: usize,
        what: &'static str,
        got: f64,
    },
    #[error("the bandwidth must be finite and positive, got {0} Hz")]
    Bandwidth(f64),
}

/// The rate of every AGV at one sampling time, bit/s, into `out`.
///
/// `se[i]` is AGV i's SE (bit/s/Hz), `serving[i]` its station, `required[i]`
/// its required rate R_i (bit/s), all stations of bandwidth `bandwidth_hz`.
/// `order` is scratch space for the guaranteed scheduler's admission order
/// (cleared and refilled; a caller keeps one buffer for a whole run).
///
/// # Errors
/// Slices of other lengths than `se`, a negative or non-finite SE or
/// requirement, a bandwidth that is not finite and positive.
pub fn rates(
    scheduler: Scheduler,
    bandwidth_hz: f64,
    se: &[f64],
    serving: &[u32],
    required: &[f64],
    order: &mut Vec<usize>,
    out: &mut [f64],
) -> Result<(), QosError> {
    let agvs = se.len();
    for (what, got) in [
        ("serving", serving.len()),
        ("required", required.len()),
        ("out", out.len()),
    ] {
        if got != agvs {
            return Err(QosError::Length { what, got, agvs });
        }
    }
    if !(bandwidth_hz.is_finite() && bandwidth_hz > 0.0) {
        return Err(QosError::Bandwidth(bandwidth_hz));
    }
    for (what, values) in [("SE", se), ("required rate", required)] {
        if let Some(agv) = values.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(QosError::Value {
                agv,
                what,
                got: values[agv],
            });
        }
    }
    // AGVs by station, then by index: each station's group is a run.
    order.clear();
    order.extend(0..agvs);
    order.sort_unstable_by_key(|&i| (serving[i], i));
    let mut start = 0;
    while start < agvs {
        let b = serving[order[start]];
        let len = order[start..]
            .iter()
            .take_while(|&&i| serving[i] == b)
            .count();
        let group = &mut order[start..start + len];
        share(scheduler, bandwidth_hz, se, required, group, out);
        start += len;
    }
    Ok(())
}

/// The rates of one station's AGVs `group` (sorted by index on entry).
fn share(
    scheduler: Scheduler,
    b: f64,
    se: &[f64],
    required: &[f64],
    group: &mut [usize],
    out: &mut [f64],
) {
    let n = group.len() as f64;
    match scheduler {
        Scheduler::EqualShare => {
            for &i in group.iter() {
                out[i] = b / n * se[i];
            }
        }
        Scheduler::Guaranteed => {
            // d_i = R_i / (B · SE_i); an AGV with SE 0 and a requirement can
            // never be served (d = ∞), one without a requirement needs no
            // time (d = 0, 0/0 taken as 0).
            let need = |i: usize| time_share(required[i], b, se[i]);
            group.sort_by(|&x, &y| need(x).total_cmp(&need(y)).then(x.cmp(&y)));
            let mut admitted = 0;
            let mut used = 0.0;
            for &i in group.iter() {
                let d = need(i);
                if used + d > 1.0 {
                    break;
                }
                used += d;
                admitted += 1;
            }
            let leftover = (1.0 - used).max(0.0);
            for (k, &i) in group.iter().enumerate() {
                let shared = leftover / n * b * se[i];
                out[i] = if k < admitted {
                    required[i] + shared
                } else {
                    shared
                };
            }
        }
    }
}

/// d = R / (B · SE), the time share a guaranteed rate R needs: an AGV with
/// SE 0 and a requirement can never be served (d = ∞), one without a
/// requirement needs no time (d = 0, 0/0 taken as 0).
fn time_share(required: f64, bandwidth_hz: f64, se: f64) -> f64 {
    if required == 0.0 {
        0.0
    } else {
        required / (bandwidth_hz * se)
    }
}

/// One AGV of a [`Station`]: its SE, its required rate and its index, which
/// breaks ties of the admission order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Member {
    pub se: f64,
    pub required_bps: f64,
    pub agv: usize,
}

/// The AGVs one station serves, as one more AGV joining them sees them: the
/// rate [`rates`] would give that AGV with them, at a cost linear in the
/// members, without scheduling the station again (what a QoS planner
/// predicts for every cell it considers, docs/model.md §3, "Objectives for
/// QoS").
#[derive(Clone, Debug, PartialEq)]
pub struct Station {
    scheduler: Scheduler,
    bandwidth_hz: f64,
    /// The members with their time shares, in the guaranteed scheduler's
    /// admission order (increasing share, ties by index).
    members: Vec<(f64, Member)>,
}

impl Station {
    /// The station of bandwidth `bandwidth_hz` serving `members`.
    ///
    /// # Errors
    /// As [`rates`]: a negative or non-finite SE or requirement, a
    /// bandwidth that is not finite and positive.
    pub fn new(
        scheduler: Scheduler,
        bandwidth_hz: f64,
        members: impl IntoIterator<Item = Member>,
    ) -> Result<Self, QosError> {
        if !(bandwidth_hz.is_finite() && bandwidth_hz > 0.0) {
            return Err(QosError::Bandwidth(bandwidth_hz));
        }
        let mut shared = Vec::new();
        for m in members {
            check_member(&m)?;
            shared.push((time_share(m.required_bps, bandwidth_hz, m.se), m));
        }
        shared.sort_by(|(x, a), (y, b)| x.total_cmp(y).then(a.agv.cmp(&b.agv)));
        Ok(Self {
            scheduler,
            bandwidth_hz,
            members: shared,
        })
    }

    /// The AGVs the station serves.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// The rate of `newcomer` served with the members: bit for bit what
    /// [`rates`] gives it at a sampling time where this station serves
    /// exactly the members and the newcomer (whose index is none of
    /// theirs).
    ///
    /// # Errors
    /// A negative or non-finite SE or requirement of the newcomer.
    pub fn rate_of(&self, newcomer: Member) -> Result<f64, QosError> {
        check_member(&newcomer)?;
        let (b, se) = (self.bandwidth_hz, newcomer.se);
        let n = (self.members.len() + 1) as f64;
        Ok(match self.scheduler {
            Scheduler::EqualShare => b / n * se,
            Scheduler::Guaranteed => {
                let d = time_share(newcomer.required_bps, b, se);
                let before =
                    |(x, m): &(f64, Member)| x.total_cmp(&d).then(m.agv.cmp(&newcomer.agv)).is_lt();
                // The admission walk of `rates` over the members with the
                // newcomer in its place: the same additions in the same order.
                let at = self.members.partition_point(before);
                let order = self.members[..at]
                    .iter()
                    .map(|&(x, _)| (x, false))
                    .chain(std::iter::once((d, true)))
                    .chain(self.members[at..].iter().map(|&(x, _)| (x, false)));
                let (mut used, mut admitted) = (0.0, false);
                for (x, me) in order {
                    if used + x > 1.0 {
                        break;
                    }
                    used += x;
                    admitted |= me;
                }
                let shared = (1.0 - used).max(0.0) / n * b * se;
                if admitted {
                    newcomer.required_bps + shared
                } else {
                    shared
                }
            }
        })
    }
}

fn check_member(m: &Member) -> Result<(), QosError> {
    for (what, got) in [("SE", m.se), ("required rate", m.required_bps)] {
        if !(got.is_finite() && got >= 0.0) {
            return Err(QosError::Value {
                agv: m.agv,
                what,
                got,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(s: Scheduler, se: &[f64], serving: &[u32], required: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; se.len()];
        rates(s, 100e6, se, serving, required, &mut Vec::new(), &mut out).unwrap();
        out
    }

    #[test]
    fn equal_share_divides_each_station_s_bandwidth() {
        // Station 0 serves AGVs 0, 2 and 3; station 1 serves AGV 1 alone.
        let r = run(
            Scheduler::EqualShare,
            &[3.0, 5.0, 6.0, 0.0],
            &[0, 1, 0, 0],
            &[0.0; 4],
        );
        assert_eq!(
            r,
            vec![100e6 / 3.0 * 3.0, 100e6 * 5.0, 100e6 / 3.0 * 6.0, 0.0]
        );
    }

    #[test]
    fn guaranteed_admits_while_the_shares_fit() {
        // One station, B = 100 MHz. Needs d = R / (B · SE): AGV 0 50 Mbit/s
        // at SE 2 → 0.25; AGV 1 25 Mbit/s at SE 1 → 0.25; AGV 2 300 Mbit/s
        // at SE 6 → 0.5. All exact in binary: they sum to 1, which fits.
        let (se, serving) = ([2.0, 1.0, 6.0], [0, 0, 0]);
        let r = run(Scheduler::Guaranteed, &se, &serving, &[50e6, 25e6, 300e6]);
        // L = 0: each gets exactly its requirement.
        assert_eq!(r, vec![50e6, 25e6, 300e6]);
        // AGV 2 needs a little more, 0.5 + 2^-20: no longer fits after the
        // two quarters (admission in increasing need, ties by index), so
        // L = 0.5 is shared by all three and AGV 2 is in outage.
        let more = 300e6 + 600e6 * (-20f64).exp2();
        let r = run(Scheduler::Guaranteed, &se, &serving, &[50e6, 25e6, more]);
        assert_eq!(r[0], 50e6 + 0.5 / 3.0 * 100e6 * 2.0);
        assert_eq!(r[1], 25e6 + 0.5 / 3.0 * 100e6 * 1.0);
        assert_eq!(r[2], 0.5 / 3.0 * 100e6 * 6.0);
        assert!(r[2] < more);
        // Two stations are scheduled apart: the same AGVs split 1 + 2.
        let r = run(Scheduler::Guaranteed, &se, &[1, 0, 0], &[50e6, 25e6, 300e6]);
        assert_eq!(r[0], 50e6 + 0.75 * 100e6 * 2.0);
        assert_eq!(r[1], 25e6 + 0.25 / 2.0 * 100e6 * 1.0);
        assert_eq!(r[2], 300e6 + 0.25 / 2.0 * 100e6 * 6.0);
    }

    #[test]
    fn guaranteed_never_admits_an_agv_it_cannot_reach() {
        // SE 0 with a requirement: infinite need, never admitted, rate 0;
        // the other AGV, alone admitted, gets the rest too.
        let r = run(Scheduler::Guaranteed, &[0.0, 4.0], &[0, 0], &[10e6, 10e6]);
        assert_eq!(r[0], 0.0);
        let l = 1.0 - 10e6 / 400e6;
        assert_eq!(r[1], 10e6 + l / 2.0 * 400e6);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut out = vec![0.0; 2];
        let mut order = Vec::new();
        let s = Scheduler::EqualShare;
        assert!(matches!(
            rates(s, 1.0, &[1.0, 1.0], &[0], &[0.0, 0.0], &mut order, &mut out),
            Err(QosError::Length {
                what: "serving",
                ..
            })
        ));
        assert!(matches!(
            rates(
                s,
                1.0,
                &[1.0, f64::NAN],
                &[0, 0],
                &[0.0, 0.0],
                &mut order,
                &mut out
            ),
            Err(QosError::Value {
                agv: 1,
                what: "SE",
                ..
            })
        ));
        assert!(matches!(
            rates(
                s,
                0.0,
                &[1.0, 1.0],
                &[0, 0],
                &[0.0, 0.0],
                &mut order,
                &mut out
            ),
            Err(QosError::Bandwidth(_))
        ));
    }
}
