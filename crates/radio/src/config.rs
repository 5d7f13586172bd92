//! The link budget of one AGV-to-BS link.

use crate::{PathLossModel, RadioError, check};
use glam::DVec2;

/// Everything the radio map needs besides the lattice and the shadowing draw.
///
/// [`Default`] gives the paper's values (its Table I, docs/model.md §1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadioConfig {
    /// Horizontal position of the base station, m.
    pub bs_position: DVec2,
    /// H_bs, antenna height of the base station, m.
    pub bs_height_m: f64,
    /// H_i, antenna height of every AGV, m.
    pub agv_height_m: f64,
    /// P, transmit power, dBm.
    pub tx_power_dbm: f64,
    /// f, carrier frequency, GHz.
    pub carrier_ghz: f64,
    /// σ², noise power over the band, dBm.
    pub noise_dbm: f64,
    /// The path-loss law.
    pub path_loss: PathLossModel,
    /// Standard deviation of the shadowing ξ, dB.
    pub shadowing_std_db: f64,
    /// Decorrelation distance d_cor of the shadowing, m: the correlation
    /// between two points at distance d is exp(-d / d_cor).
    pub decorrelation_m: f64,
}

impl Default for RadioConfig {
    fn default() -> Self {
        Self {
            bs_position: DVec2::new(25.0, 25.0),
            bs_height_m: 15.0,
            agv_height_m: 1.0,
            // 20 mW.
            tx_power_dbm: 10.0 * 20f64.log10(),
            carrier_ghz: 6.0,
            noise_dbm: -94.0,
            path_loss: PathLossModel::InfShNlos,
            shadowing_std_db: 5.9,
            decorrelation_m: 20.0,
        }
    }
}

impl RadioConfig {
    /// This configuration with another path-loss model and, for the models of
    /// the standard, the shadowing std the standard gives for it (a custom
    /// model keeps the current std).
    pub fn with_path_loss(self, path_loss: PathLossModel) -> Self {
        Self {
            path_loss,
            shadowing_std_db: path_loss
                .shadowing_std_db()
                .unwrap_or(self.shadowing_std_db),
            ..self
        }
    }

    /// Refuses any parameter that would make the map meaningless: a
    /// non-finite value anywhere, a non-positive carrier, a negative height,
    /// a negative shadowing std or a non-positive decorrelation distance.
    ///
    /// Equal BS and AGV heights are allowed: the distance is then horizontal,
    /// clamped at [`MIN_DISTANCE_M`](crate::MIN_DISTANCE_M).
    pub fn validate(&self) -> Result<(), RadioError> {
        let p = self.bs_position;
        check("BS x position (m)", p.x, p.x.is_finite(), "finite")?;
        check("BS y position (m)", p.y, p.y.is_finite(), "finite")?;
        let h = self.bs_height_m;
        check("BS height (m)", h, h.is_finite() && h >= 0.0, ">= 0")?;
        let h = self.agv_height_m;
        check(
            "AGV antenna height (m)",
            h,
            h.is_finite() && h >= 0.0,
            ">= 0",
        )?;
        let t = self.tx_power_dbm;
        check("transmit power (dBm)", t, t.is_finite(), "finite")?;
        let f = self.carrier_ghz;
        check(
            "carrier frequency (GHz)",
            f,
            f.is_finite() && f > 0.0,
            "> 0",
        )?;
        let n = self.noise_dbm;
        check("noise power (dBm)", n, n.is_finite(), "finite")?;
        self.path_loss.validate()?;
        crate::shadowing::check_shadowing(self.shadowing_std_db, self.decorrelation_m)
    }

    /// The 3-D distance from an AGV antenna at `p` to the BS antenna, m.
    pub fn distance_3d_m(&self, p: DVec2) -> f64 {
        let dh = self.bs_height_m - self.agv_height_m;
        (p.distance_squared(self.bs_position) + dh * dh).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_table_one() {
        let c = RadioConfig::default();
        assert!((c.tx_power_dbm - 13.0103).abs() < 1e-4);
        assert!(c.validate().is_ok());
        // Right under the BS the distance is the height difference.
        assert_eq!(c.distance_3d_m(c.bs_position), 14.0);
    }

    #[test]
    fn refuses_bad_parameters() {
        let ok = RadioConfig::default();
        let bad = [
            RadioConfig {
                carrier_ghz: 0.0,
                ..ok
            },
            RadioConfig {
                carrier_ghz: f64::NAN,
                ..ok
            },
            RadioConfig {
                bs_height_m: -1.0,
                ..ok
            },
            RadioConfig {
                bs_position: DVec2::new(f64::INFINITY, 0.0),
                ..ok
            },
            RadioConfig {
                shadowing_std_db: -0.1,
                ..ok
            },
            RadioConfig {
                decorrelation_m: 0.0,
                ..ok
            },
            RadioConfig {
                noise_dbm: f64::NEG_INFINITY,
                ..ok
            },
            RadioConfig {
                tx_power_dbm: f64::NAN,
                ..ok
            },
        ];
        for c in bad {
            assert!(c.validate().is_err(), "{c:?}");
        }
        let same_height = RadioConfig {
            agv_height_m: 15.0,
            ..ok
        };
        assert!(same_height.validate().is_ok());
    }

    #[test]
    fn model_change_takes_the_standard_std() {
        let c = RadioConfig::default().with_path_loss(PathLossModel::InfDlNlos);
        assert_eq!(c.shadowing_std_db, 7.2);
        let custom = PathLossModel::Custom {
            a: 2.0,
            b_db: 30.0,
            c: 2.0,
        };
        assert_eq!(c.with_path_loss(custom).shadowing_std_db, 7.2);
    }
}
