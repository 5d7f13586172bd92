//! Several base stations: association and interference (docs/model.md §1,
//! "Several base stations").

use crate::{RadioConfig, RadioError};

/// The most base stations of a network: each costs one shadowing field (one
/// FFT per pair of trials, about 1.7 ms on the paper's lattice) and one path
/// loss per cell and per query, and 64 access points are more than any hall
/// of the size the limits allow needs.
pub const MAX_STATIONS: usize = 64;

/// What the other stations' signals are to the serving one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interference {
    /// They are not heard: SNR of the serving station (the paper's model).
    #[default]
    None,
    /// Stations on the serving station's channel interfere:
    /// SINR = P_serving / (N + Σ P_other), in linear units.
    CoChannel,
}

/// One base station's link: its own position, height, power and path loss
/// ([`RadioConfig`]), and its channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// The link budget of an AGV to this station.
    pub config: RadioConfig,
    /// Stations on the same channel interfere with each other under
    /// [`Interference::CoChannel`].
    pub channel: u32,
}

/// The base stations of a hall, in the order that numbers them (the
/// `serving_bs` index), and how they interfere.
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    links: Vec<Link>,
    interference: Interference,
}

impl Network {
    /// A network of `links`: 1..=[`MAX_STATIONS`] of them, each valid
    /// ([`RadioConfig::validate`]), all with the same noise power and AGV
    /// antenna height, which belong to the receiver, not to a station.
    pub fn new(links: Vec<Link>, interference: Interference) -> Result<Self, RadioError> {
        if links.is_empty() || links.len() > MAX_STATIONS {
            return Err(RadioError::StationCount {
                got: links.len(),
                max: MAX_STATIONS,
            });
        }
        let first = links[0].config;
        for (station, link) in links.iter().enumerate() {
            let c = &link.config;
            c.validate().map_err(|e| RadioError::Station {
                station,
                source: Box::new(e),
            })?;
            let receiver = [
                ("noise power", c.noise_dbm, first.noise_dbm),
                ("AGV antenna height", c.agv_height_m, first.agv_height_m),
            ];
            if let Some(&(what, _, _)) = receiver.iter().find(|(_, a, b)| a != b) {
                return Err(RadioError::ReceiverMismatch { station, what });
            }
        }
        Ok(Self {
            links,
            interference,
        })
    }

    /// The paper's network: one station, no interference.
    pub fn single(config: RadioConfig) -> Self {
        Self {
            links: vec![Link { config, channel: 0 }],
            interference: Interference::None,
        }
    }

    /// The stations, in their order.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// How the stations interfere.
    pub fn interference(&self) -> Interference {
        self.interference
    }

    /// Index of the serving station and the SINR in dB, from the SNR of each
    /// station's link alone (`snr_db[b]`, dB over the common noise).
    ///
    /// The serving station is the one received strongest; with a common
    /// noise that is the highest SNR, ties to the smaller index. Interference
    /// is summed in linear units relative to the noise: SINR = S / (1 + Σ I)
    /// with S and I each 10^(SNR/10). A station with no co-channel neighbour
    /// keeps its SNR bit for bit.
    #[inline]
    pub(crate) fn combine(&self, snr_db: &[f64]) -> (usize, f64) {
        let mut serving = 0;
        for (b, &s) in snr_db.iter().enumerate().skip(1) {
            // `>` keeps the first of equal powers; a NaN never wins, and
            // the map refuses the non-finite SE it leads to.
            if s > snr_db[serving] {
                serving = b;
            }
        }
        let own = snr_db[serving];
        if self.interference == Interference::None {
            return (serving, own);
        }
        let channel = self.links[serving].channel;
        let mut interference = 0.0;
        let mut heard = false;
        for (b, link) in self.links.iter().enumerate() {
            if b != serving && link.channel == channel {
                interference += 10f64.powf(snr_db[b] / 10.0);
                heard = true;
            }
        }
        if !heard {
            return (serving, own);
        }
        (
            serving,
            own - 10.0 * interference.ln_1p() / std::f64::consts::LN_10,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn link(x: f64, channel: u32) -> Link {
        Link {
            config: RadioConfig {
                bs_position: DVec2::new(x, 0.0),
                ..RadioConfig::default()
            },
            channel,
        }
    }

    #[test]
    fn sizes_and_receivers_are_checked() {
        assert!(matches!(
            Network::new(vec![], Interference::None),
            Err(RadioError::StationCount { got: 0, .. })
        ));
        let many = vec![link(1.0, 0); MAX_STATIONS + 1];
        assert!(Network::new(many, Interference::None).is_err());
        let mut other_noise = link(2.0, 0);
        other_noise.config.noise_dbm = -90.0;
        let e = Network::new(vec![link(1.0, 0), other_noise], Interference::None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "base station 1: noise power must be the same for every station"
        );
        let mut bad = link(2.0, 0);
        bad.config.carrier_ghz = 0.1;
        let e = Network::new(vec![link(1.0, 0), bad], Interference::None).unwrap_err();
        assert!(e.to_string().starts_with("base station 1: carrier"), "{e}");
    }

    #[test]
    fn association_and_sinr_by_hand() {
        let net = Network::new(
            vec![link(0.0, 0), link(1.0, 0), link(2.0, 1)],
            Interference::CoChannel,
        )
        .unwrap();
        // Station 1 serves at 20 dB; station 0 (10 dB) shares its channel,
        // station 2 (15 dB) does not: SINR = 100 / (1 + 10) = 9.0909.
        let (s, sinr) = net.combine(&[10.0, 20.0, 15.0]);
        assert_eq!(s, 1);
        assert!(
            (sinr - 10.0 * (100.0f64 / 11.0).log10()).abs() < 1e-12,
            "{sinr}"
        );
        // Station 2 serves alone on its channel: its SNR, bit for bit.
        assert_eq!(net.combine(&[10.0, 12.0, 15.0]), (2, 15.0));
        // Equal powers: the smaller index serves, and on one channel the
        // other is an equal interferer: SINR = S / (1 + S) < 1.
        let (s, sinr) = net.combine(&[30.0, 30.0, -50.0]);
        assert_eq!(s, 0);
        assert!((sinr - 10.0 * (1000.0f64 / 1001.0).log10()).abs() < 1e-12);
        let quiet = Network::new(net.links().to_vec(), Interference::None).unwrap();
        assert_eq!(quiet.combine(&[30.0, 30.0, -50.0]), (0, 30.0));
    }
}
