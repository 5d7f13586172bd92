//! Nav2 / ROS maps (a YAML file naming a PGM or PNG image) read the way
//! nav2_map_server reads them (docs/model.md §2, "Maps from Nav2").
//!
//! * YAML keys: `image` (relative to the YAML file's folder unless absolute),
//!   `resolution` (m per pixel), `origin` [x, y, yaw] (the map frame position
//!   of the lower-left pixel's lower-left corner), `negate` (0/1 or a
//!   boolean), `occupied_thresh`, `free_thresh`, and `mode` (`trinary`, the
//!   default, `scale` or `raw`). Every key but `mode` is required, as in
//!   map_server. A yaw other than 0 is refused: the layout is axis-aligned in
//!   the map frame.
//! * Pixels: shade = the mean of the red, green and blue channels on a
//!   0..1 scale (grey images have three equal channels); in trinary mode an
//!   alpha channel joins the mean as opacity (opaque = 1), as map_server does.
//!   occ = negate ? shade : 1 − shade. Trinary: occ > occupied_thresh is
//!   occupied (100), occ < free_thresh free (0), anything else unknown (−1).
//!   Scale: a pixel that is not fully opaque is unknown, else occupied or free
//!   by the same thresholds, and in between rint((occ − free) / (occupied −
//!   free) · 100). Raw: round(shade · 255) when it lies in 0..=100, else
//!   unknown (negate plays no part).
//! * Rows are flipped: the image's top row is the map's last (largest y).
//!
//! map_server computes in the quantum scale of its image library (16 bits);
//! the mean is taken the same way here (8-bit values times 257, divided by
//! 65535), so that a shade lands on the same side of a threshold.
//!
//! Only PNG and PNM (PGM, PPM, PBM) images are read: what map_saver writes
//! and what maps are shared as.

use serde_norway::Value;
use std::path::{Path, PathBuf};

/// map_server's cell values: free, occupied and unknown.
pub const FREE: i8 = 0;
pub const OCCUPIED: i8 = 100;
pub const UNKNOWN: i8 = -1;

/// How pixels become cell values (the YAML's `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Trinary,
    Scale,
    Raw,
}

/// The YAML file's parameters, the image path resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct MapParameters {
    pub image: PathBuf,
    pub resolution_m: f64,
    pub origin_m: [f64; 2],
    pub negate: bool,
    pub occupied_thresh: f64,
    pub free_thresh: f64,
    pub mode: Mode,
}

/// A map: `width` x `height` cells of `resolution_m`, cell (x, y) the value
/// `values[y·width + x]`, y = 0 the bottom row (map_server's order).
#[derive(Clone, PartialEq)]
pub struct RosMap {
    pub width: u32,
    pub height: u32,
    pub resolution_m: f64,
    pub origin_m: [f64; 2],
    pub values: Vec<i8>,
}

impl std::fmt::Debug for RosMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Millions of values would bury the rest.
        f.debug_struct("RosMap")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("resolution_m", &self.resolution_m)
            .field("origin_m", &self.origin_m)
            .finish_non_exhaustive()
    }
}

impl RosMap {
    /// Width and height in metres.
    pub fn extent_m(&self) -> [f64; 2] {
        [
            f64::from(self.width) * self.resolution_m,
            f64::from(self.height) * self.resolution_m,
        ]
    }
}

impl RosMap {
    /// Refuses a map that reaches beyond ±`max_coordinate_m` in the map frame
    /// (its origin, or the far corner of its image) or whose pixels are
    /// smaller than `min_resolution_m`, naming the YAML file `yaml` and the
    /// key. map_server has no such bounds; a user of the map in f32 (the
    /// grid's parry2d) needs them, or positions far out collapse together.
    pub fn check_bounds(
        &self,
        yaml: &Path,
        max_coordinate_m: f64,
        min_resolution_m: f64,
    ) -> Result<(), RosMapError> {
        let refuse = |reason: String| Err(RosMapError::new(yaml, reason));
        if self.resolution_m < min_resolution_m {
            return refuse(format!(
                "`resolution` {} m is below the smallest pixel of {min_resolution_m} m",
                self.resolution_m
            ));
        }
        let [x0, y0] = self.origin_m;
        if x0.abs().max(y0.abs()) > max_coordinate_m {
            return refuse(format!(
                "`origin` ({x0}, {y0}) m is beyond the coordinate limit of {max_coordinate_m} m"
            ));
        }
        let [w, h] = self.extent_m();
        let (x1, y1) = (x0 + w, y0 + h);
        if x1.abs().max(y1.abs()) > max_coordinate_m {
            return refuse(format!(
                "`origin` ({x0}, {y0}) m and {} x {} pixels of `resolution` {} m reach ({x1}, {y1}) m, beyond the coordinate limit of {max_coordinate_m} m",
                self.width, self.height, self.resolution_m
            ));
        }
        Ok(())
    }
}

/// Why a map cannot be read: the file, and what is wrong with it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}: {reason}")]
pub struct RosMapError {
    pub file: String,
    pub reason: String,
}

impl RosMapError {
    fn new(file: &Path, reason: impl Into<String>) -> Self {
        Self {
            file: file.display().to_string(),
            reason: reason.into(),
        }
    }
}

impl From<infile::InputError> for RosMapError {
    fn from(e: infile::InputError) -> Self {
        Self::new(&e.file, e.problem.to_string())
    }
}

/// The largest map YAML file, bytes: a map_server YAML is a few lines; 1 MiB
/// leaves room for any comments (docs/model.md §8, "Input files").
pub const MAX_YAML_BYTES: u64 = 1 << 20;

/// The largest image file of a map of at most `max_pixels` pixels: 8 bytes
/// a pixel, what a binary PNM or an uncompressed PNG of 16-bit RGBA takes,
/// plus 1 MiB of headers, chunks and comments (docs/model.md §8, "Input
/// files").
pub fn max_image_bytes(max_pixels: u64) -> u64 {
    max_pixels.saturating_mul(8).saturating_add(1 << 20)
}

/// Reads the map that the YAML file at `yaml` describes; an image of more
/// than `max_pixels` pixels is refused before it is decoded. Both files
/// must be regular files within their size limits ([`MAX_YAML_BYTES`],
/// [`max_image_bytes`]), checked before they are read.
pub fn load(yaml: &Path, max_pixels: u64) -> Result<RosMap, RosMapError> {
    let text = infile::read_text_bounded(yaml, MAX_YAML_BYTES)?;
    let folder = yaml.parent().unwrap_or(Path::new(""));
    let parameters = parse_yaml(&text, folder).map_err(|reason| RosMapError::new(yaml, reason))?;
    let image = read_image(&parameters.image, max_pixels)?;
    Ok(classify(&image, &parameters))
}

/// The image file the map's YAML `yaml` names, as [`load`] would read it.
pub fn image_path(yaml: &Path) -> Result<PathBuf, RosMapError> {
    let text = infile::read_text_bounded(yaml, MAX_YAML_BYTES)?;
    let folder = yaml.parent().unwrap_or(Path::new(""));
    let parameters = parse_yaml(&text, folder).map_err(|reason| RosMapError::new(yaml, reason))?;
    Ok(parameters.image)
}

fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        _ => e.to_string(),
    }
}

/// The parameters of a map YAML file whose folder is `folder`; the error is
/// one line naming the key.
pub fn parse_yaml(text: &str, folder: &Path) -> Result<MapParameters, String> {
    // map_server's yaml-cpp reads a file that starts with a byte-order mark;
    // serde_norway would take the mark for a first document.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // The YAML parser takes quadratic time on deep flow mappings before its
    // recursion limit refuses them (docs/model.md §8, "Input files").
    infile::check_nesting(text, infile::MAX_NESTING).map_err(|e| e.to_string())?;
    let doc: Value = serde_norway::from_str(text).map_err(|e| format!("malformed YAML: {e}"))?;
    if !doc.is_mapping() {
        return Err("a map file is a YAML mapping of keys".into());
    }
    let get = |key: &str| doc.get(key).ok_or_else(|| format!("missing key `{key}`"));
    let number = |key: &str| -> Result<f64, String> {
        let v = get(key)?
            .as_f64()
            .ok_or_else(|| format!("`{key}` must be a number"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("`{key}` must be finite, got {v}"))
        }
    };
    let image = get("image")?
        .as_str()
        .ok_or("`image` must be a file name")?;
    if image.is_empty() {
        return Err("`image` is empty".into());
    }
    let resolution_m = number("resolution")?;
    if resolution_m <= 0.0 {
        return Err(format!("`resolution` must be positive, got {resolution_m}"));
    }
    let origin = get("origin")?
        .as_sequence()
        .ok_or("`origin` must be a list [x, y, yaw]")?;
    if origin.len() != 3 {
        return Err(format!(
            "`origin` must have 3 elements [x, y, yaw], not {}",
            origin.len()
        ));
    }
    let mut o = [0.0; 3];
    for (k, v) in origin.iter().enumerate() {
        o[k] = v
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`origin[{k}]` must be a finite number"))?;
    }
    if o[2] != 0.0 {
        return Err(format!(
            "`origin` has a yaw of {} rad: only maps aligned with the map frame (yaw 0) are supported",
            o[2]
        ));
    }
    let free_thresh = number("free_thresh")?;
    let occupied_thresh = number("occupied_thresh")?;
    let mode = match doc.get("mode") {
        None => Mode::Trinary,
        Some(m) => match m.as_str() {
            Some("trinary") => Mode::Trinary,
            Some("scale") => Mode::Scale,
            Some("raw") => Mode::Raw,
            _ => return Err("`mode` must be `trinary`, `scale` or `raw`".into()),
        },
    };
    // map_server reads negate as an integer, else as a boolean.
    let negate = match get("negate")? {
        Value::Number(n) => match n.as_i64() {
            Some(i) => i != 0,
            None => return Err("`negate` must be 0, 1, true or false".into()),
        },
        Value::Bool(b) => *b,
        _ => return Err("`negate` must be 0, 1, true or false".into()),
    };
    let image = Path::new(image);
    let image = if image.is_absolute() {
        image.to_path_buf()
    } else {
        folder.join(image)
    };
    Ok(MapParameters {
        image,
        resolution_m,
        origin_m: [o[0], o[1]],
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// Decodes a PNG or PNM image, refusing one of more than `max_pixels`
/// pixels from its header, before anything of its size is allocated.
/// The file must be a regular one of at most [`max_image_bytes`], checked
/// before it is read.
pub fn read_image(path: &Path, max_pixels: u64) -> Result<image::DynamicImage, RosMapError> {
    let bytes = infile::read_bounded(path, max_image_bytes(max_pixels))?;
    let open = || {
        image::io::Reader::new(std::io::Cursor::new(bytes.as_slice()))
            .with_guessed_format()
            .map_err(|e| RosMapError::new(path, io_reason(&e)))
    };
    let reader = open()?;
    if reader.format().is_none() {
        return Err(RosMapError::new(path, "not a PNG or PGM/PPM/PBM image"));
    }
    let not_image = |e: image::ImageError| {
        RosMapError::new(path, format!("not a PNG or PGM/PPM/PBM image: {e}"))
    };
    let (w, h) = reader.into_dimensions().map_err(not_image)?;
    let pixels = u64::from(w) * u64::from(h);
    if pixels == 0 {
        return Err(RosMapError::new(path, "the image has no pixels"));
    }
    if pixels > max_pixels {
        return Err(RosMapError::new(
            path,
            format!("{w} x {h} pixels is more than the limit of {max_pixels}"),
        ));
    }
    let mut reader = open()?;
    // The header was checked above; the decoder's own allocation limit would
    // refuse large but admitted maps.
    reader.no_limits();
    reader.decode().map_err(not_image)
}

/// The cell values of an image by map_server's rules (see the crate
/// documentation), bottom row first.
pub fn classify(image: &image::DynamicImage, p: &MapParameters) -> RosMap {
    use image::DynamicImage as D;
    let (width, height) = (image.width(), image.height());
    let mut values = vec![UNKNOWN; width as usize * height as usize];
    // 8-bit channels to map_server's 16-bit quantum scale.
    const Q8: u32 = 257;
    let mut put = |x: u32, y: u32, rgb: [u32; 3], alpha: Option<u32>| {
        let row = (height - 1 - y) as usize;
        values[row * width as usize + x as usize] = cell_value(rgb, alpha, p);
    };
    match image {
        D::ImageLuma8(img) => img
            .enumerate_pixels()
            .for_each(|(x, y, v)| put(x, y, [u32::from(v[0]) * Q8; 3], None)),
        D::ImageLumaA8(img) => img
            .enumerate_pixels()
            .for_each(|(x, y, v)| put(x, y, [u32::from(v[0]) * Q8; 3], Some(u32::from(v[1]) * Q8))),
        D::ImageLuma16(img) => img
            .enumerate_pixels()
            .for_each(|(x, y, v)| put(x, y, [u32::from(v[0]); 3], None)),
        D::ImageLumaA16(img) => img
            .enumerate_pixels()
            .for_each(|(x, y, v)| put(x, y, [u32::from(v[0]); 3], Some(u32::from(v[1])))),
        D::ImageRgb16(img) => img
            .enumerate_pixels()
            .for_each(|(x, y, v)| put(x, y, [0, 1, 2].map(|c| u32::from(v[c])), None)),
        D::ImageRgba16(img) => img.enumerate_pixels().for_each(|(x, y, v)| {
            put(
                x,
                y,
                [0, 1, 2].map(|c| u32::from(v[c])),
                Some(u32::from(v[3])),
            )
        }),
        D::ImageRgba8(img) => img.enumerate_pixels().for_each(|(x, y, v)| {
            put(
                x,
                y,
                [0, 1, 2].map(|c| u32::from(v[c]) * Q8),
                Some(u32::from(v[3]) * Q8),
            )
        }),
        // RGB, and anything PNG or PNM do not decode to, as 8-bit RGB.
        other => other
            .to_rgb8()
            .enumerate_pixels()
            .for_each(|(x, y, v)| put(x, y, [0, 1, 2].map(|c| u32::from(v[c]) * Q8), None)),
    }
    RosMap {
        width,
        height,
        resolution_m: p.resolution_m,
        origin_m: p.origin_m,
        values,
    }
}

/// One pixel's value, its channels on the 16-bit scale (0..=65535).
pub fn cell_value(rgb: [u32; 3], alpha: Option<u32>, p: &MapParameters) -> i8 {
    const MAX: f64 = 65535.0;
    let mut sum = f64::from(rgb[0] + rgb[1] + rgb[2]);
    let mut n = 3.0;
    if let (Mode::Trinary, Some(a)) = (p.mode, alpha) {
        sum += f64::from(a);
        n = 4.0;
    }
    let shade = sum / n / MAX;
    let occ = if p.negate { shade } else { 1.0 - shade };
    match p.mode {
        Mode::Trinary => threshold(occ, p).unwrap_or(UNKNOWN),
        Mode::Scale => {
            if alpha.is_some_and(|a| a != 65535) {
                UNKNOWN
            } else {
                threshold(occ, p).unwrap_or_else(|| {
                    let v = ((occ - p.free_thresh) / (p.occupied_thresh - p.free_thresh) * 100.0)
                        .round_ties_even();
                    // Between the thresholds the quotient lies in [0, 1].
                    v.clamp(0.0, 100.0) as i8
                })
            }
        }
        Mode::Raw => {
            let v = (shade * 255.0).round();
            if (0.0..=100.0).contains(&v) {
                v as i8
            } else {
                UNKNOWN
            }
        }
    }
}

fn threshold(occ: f64, p: &MapParameters) -> Option<i8> {
    if p.occupied_thresh < occ {
        Some(OCCUPIED)
    } else if occ < p.free_thresh {
        Some(FREE)
    } else {
        None
    }
}

#[cfg(test)]
mod tests;
