#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The schedulers' rules over random fleets (docs/model.md §5, "QoS"):
//! equal shares use the whole time of each station; guaranteed rates are
//! admitted in increasing need while they fit, and what is left is shared.

use proptest::prelude::*;
use qos::{Member, Scheduler, Station, rates};

const B: f64 = 100e6;

fn fleet() -> impl Strategy<Value = (Vec<f64>, Vec<u32>, Vec<f64>)> {
    (1usize..12).prop_flat_map(|n| {
        (
            prop::collection::vec(prop_oneof![1 => Just(0.0), 6 => 0.1f64..12.0], n),
            prop::collection::vec(0u32..3, n),
            prop::collection::vec(prop_oneof![1 => Just(0.0), 4 => 1e6f64..400e6], n),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn equal_shares_use_each_station_s_whole_time((se, serving, required) in fleet()) {
        let mut out = vec![0.0; se.len()];
        rates(Scheduler::EqualShare, B, &se, &serving, &required, &mut Vec::new(), &mut out).unwrap();
        for b in 0..3 {
            let group: Vec<usize> = (0..se.len()).filter(|&i| serving[i] == b).collect();
            for &i in &group {
                prop_assert_eq!(out[i], B / group.len() as f64 * se[i]);
            }
        }
    }

    #[test]
    fn guaranteed_rates_follow_their_admission_rule((se, serving, required) in fleet()) {
        let mut out = vec![0.0; se.len()];
        rates(Scheduler::Guaranteed, B, &se, &serving, &required, &mut Vec::new(), &mut out).unwrap();
        for b in 0..3 {
            let group: Vec<usize> = (0..se.len()).filter(|&i| serving[i] == b).collect();
            if group.is_empty() {
                continue;
            }
            let need = |i: usize| if required[i] == 0.0 { 0.0 } else { required[i] / (B * se[i]) };
            // The admitted set, by brute force: the longest prefix of the
            // AGVs sorted by need (then index) whose needs sum to at most 1.
            let mut sorted = group.clone();
            sorted.sort_by(|&x, &y| need(x).total_cmp(&need(y)).then(x.cmp(&y)));
            let mut used = 0.0;
            let mut admitted = Vec::new();
            for &i in &sorted {
                if used + need(i) > 1.0 { break; }
                used += need(i);
                admitted.push(i);
            }
            let l = (1.0 - used).max(0.0);
            let n = group.len() as f64;
            for &i in &group {
                let shared = l / n * B * se[i];
                if admitted.contains(&i) {
                    prop_assert_eq!(out[i], required[i] + shared);
                    prop_assert!(out[i] >= required[i]);
                } else {
                    prop_assert_eq!(out[i], shared);
                    // Not admitted: it needed more than was left.
                    prop_assert!(need(i) > 1.0 - used || need(i).is_infinite());
                }
            }
            // The station's time is used, not exceeded: Σ r/(B·SE) over AGVs
            // with SE > 0 is 1 up to rounding when any such AGV exists.
            let time: f64 = group.iter().filter(|&&i| se[i] > 0.0).map(|&i| out[i] / (B * se[i])).sum();
            prop_assert!(time <= 1.0 + 1e-9, "{}", time);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// What a planner predicts for one more AGV on a station is the rate the
    /// fleet then gets: [`Station::rate_of`] equals [`rates`] for every AGV
    /// of every station, under both schedulers, bit for bit.
    #[test]
    fn a_newcomer_s_rate_is_the_scheduled_one((se, serving, required) in fleet(), guaranteed in any::<bool>()) {
        let scheduler = if guaranteed { Scheduler::Guaranteed } else { Scheduler::EqualShare };
        let mut out = vec![0.0; se.len()];
        rates(scheduler, B, &se, &serving, &required, &mut Vec::new(), &mut out).unwrap();
        let member = |i: usize| Member { se: se[i], required_bps: required[i], agv: i };
        for i in 0..se.len() {
            let others = (0..se.len()).filter(|&j| j != i && serving[j] == serving[i]).map(member);
            let station = Station::new(scheduler, B, others).unwrap();
            prop_assert_eq!(station.rate_of(member(i)).unwrap().to_bits(), out[i].to_bits(), "AGV {}", i);
        }
    }
}

#[test]
fn a_newcomer_that_just_fits_is_admitted_and_one_beyond_is_not() {
    // Members need 0.25 and 0.25 (50 Mbit/s at SE 2, 25 at SE 1); a newcomer
    // at SE 6 needing 300 Mbit/s (0.5) just fits, and gets exactly that.
    let members = [(2.0, 50e6, 0), (1.0, 25e6, 1)].map(|(se, r, agv)| Member {
        se,
        required_bps: r,
        agv,
    });
    let station = Station::new(Scheduler::Guaranteed, B, members).unwrap();
    let fits = Member {
        se: 6.0,
        required_bps: 300e6,
        agv: 2,
    };
    assert_eq!(station.rate_of(fits).unwrap(), 300e6);
    // 2^-20 more share no longer fits: L = 0.5 shared by three.
    let beyond = Member {
        required_bps: 300e6 + 600e6 * (-20f64).exp2(),
        ..fits
    };
    assert_eq!(station.rate_of(beyond).unwrap(), 0.5 / 3.0 * B * 6.0);
    // Equal shares: a third of the bandwidth.
    let equal = Station::new(Scheduler::EqualShare, B, members).unwrap();
    assert_eq!(equal.rate_of(fits).unwrap(), B / 3.0 * 6.0);
    assert!(
        station
            .rate_of(Member {
                se: f64::NAN,
                ..fits
            })
            .is_err()
    );
}
