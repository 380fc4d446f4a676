//! C3D files: the vertical ground reaction of each force plate and the
//! gait events, read by the format's specification (c3d.org, "The C3D File
//! Format User Guide", 2008), every read bounds-checked.
//!
//! Why not a crate: the one maintained-looking Rust reader, `c3dio` 0.8
//! (no release since April 2024), takes event times from the header's 18
//! slots and ignores `EVENT:TIMES` (a `TODO` in its source), which is where
//! Vicon, Qualisys and ezc3d put them; panics on malformed files (an
//! `unwrap` on a missing `FORCE_PLATFORM:CHANNEL`, unchecked indexing in
//! parameter records); silently drops the frames a truncated file lacks;
//! and files a type-4 plate's calibration matrix under the wrong plate.
//! `c3d-rs` 0.1 is an early port without force plates. The part of the
//! format this needs is small: a header block, a parameter section of
//! named, typed arrays, and frames of samples.
//!
//! What is read:
//! - **Header** (block 1): the parameter block, frame range, point and
//!   analog counts, the data's format (a negative scale: floats) and start
//!   block, the frame rate. The processor (Intel, DEC, MIPS) from the
//!   parameter block sets the byte order and DEC's float layout.
//! - **Analog channels**: real = (raw − `OFFSET`) × `SCALE` × `GEN_SCALE`,
//!   in `UNITS` (N, kN or lbf, converted to N). `ANALOG:FORMAT` `UNSIGNED`
//!   reads integer samples as unsigned. A NaN sample (C3D's mark of an
//!   invalid one in float files) is refused.
//! - **Force plates** (`FORCE_PLATFORM:USED`, `TYPE` 1–4, `CHANNEL`,
//!   `CORNERS`, `ORIGIN`, `CAL_MATRIX` for type 4): the plate's force
//!   channels (type 3: the sums of its eight), turned into the lab frame by
//!   the axes its corners give (x from corner 2 to 1, y from 4 to 1, z = x ×
//!   y), and negated: the plate measures the foot's push, the foot gets the
//!   reaction. Its component along the lab's vertical (`POINT:Y_SCREEN`,
//!   default +Z) is the vertical ground reaction, N, positive up.
//! - **Events** (`EVENT:USED`, `TIMES` as minutes and seconds, `LABELS`,
//!   `CONTEXTS`): "Foot Strike" and "Foot Off" with context Left or Right;
//!   other events are ignored.
//!
//! Sample k is at (first frame − 1)/frame rate + k/analog rate s, the time
//! axis event times are on.

use std::collections::HashMap;

use super::forces::{EventKind, ForceRecording, ForceSignal, Format, GaitEvent, Side};
use crate::error::{field_error, Result};

/// Bytes in a block.
const BLOCK: usize = 512;
/// The header's second byte in every C3D file.
const KEY: u8 = 0x50;
/// N per lbf.
const NEWTONS_PER_LBF: f64 = 4.448_221_615_260_5;

/// Byte order and float layout, from the parameter block's fourth byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Processor {
    Intel,
    Dec,
    Mips,
}

impl Processor {
    fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Processor::Mips => u16::from_be_bytes(b),
            _ => u16::from_le_bytes(b),
        }
    }

    fn i16(self, b: [u8; 2]) -> i16 {
        self.u16(b) as i16
    }

    fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            // VAX F-float: words swapped, exponent bias 128 with the point
            // before the hidden bit: an IEEE float four times too large.
            Processor::Dec => f32::from_le_bytes([b[2], b[3], b[0], b[1]]) / 4.0,
        }
    }
}

/// A parameter's values.
#[derive(Debug, Clone, PartialEq)]
enum Data {
    Char(Vec<u8>),
    Byte(Vec<u8>),
    Int(Vec<i16>),
    Float(Vec<f32>),
}

/// One parameter: its dimensions and values.
#[derive(Debug, Clone, PartialEq)]
struct Param {
    dims: Vec<usize>,
    data: Data,
}

/// The parameter section: every parameter by `GROUP:NAME`.
#[derive(Debug, Default)]
struct Params {
    by_name: HashMap<String, Param>,
}

/// A field of the file: `GROUP:NAME`.
fn key(group: &str, name: &str) -> String {
    format!("{group}:{name}")
}

impl Params {
    fn get(&self, group: &str, name: &str) -> Option<&Param> {
        self.by_name.get(&key(group, name))
    }

    /// Numbers (integer, byte or float parameters) as f64.
    fn numbers(&self, group: &str, name: &str) -> Result<Option<Vec<f64>>> {
        let Some(p) = self.get(group, name) else {
            return Ok(None);
        };
        Ok(Some(match &p.data {
            Data::Int(v) => v.iter().map(|&x| f64::from(x)).collect(),
            Data::Byte(v) => v.iter().map(|&x| f64::from(x)).collect(),
            Data::Float(v) => v.iter().map(|&x| f64::from(x)).collect(),
            Data::Char(_) => {
                return Err(field_error(key(group, name), "expected numbers, got text"))
            }
        }))
    }

    /// A count (a 16-bit integer read unsigned, or a float); `None` if absent.
    fn count(&self, group: &str, name: &str) -> Result<Option<usize>> {
        let Some(p) = self.get(group, name) else {
            return Ok(None);
        };
        let value = match &p.data {
            Data::Int(v) => v.first().map(|&x| f64::from(x as u16)),
            Data::Byte(v) => v.first().map(|&x| f64::from(x)),
            Data::Float(v) => v.first().map(|&x| f64::from(x)),
            Data::Char(_) => None,
        };
        match value {
            Some(v) if v.is_finite() && v >= 0.0 && v.fract() == 0.0 => Ok(Some(v as usize)),
            _ => Err(field_error(key(group, name), "expected a count")),
        }
    }

    /// Text values: a character array's first dimension is each string's length.
    fn strings(&self, group: &str, name: &str) -> Result<Option<Vec<String>>> {
        let Some(p) = self.get(group, name) else {
            return Ok(None);
        };
        let Data::Char(bytes) = &p.data else {
            return Err(field_error(key(group, name), "expected text"));
        };
        let width = p.dims.first().copied().unwrap_or(bytes.len()).max(1);
        Ok(Some(
            bytes
                .chunks(width)
                .map(|c| {
                    String::from_utf8_lossy(c)
                        .trim_matches(|ch: char| ch == ' ' || ch == '\0')
                        .to_string()
                })
                .collect(),
        ))
    }

    /// `NAME`, `NAME2`, `NAME3`, … joined (more than 255 channels are split so).
    fn joined<T>(
        &self,
        group: &str,
        name: &str,
        read: impl Fn(&Params, &str, &str) -> Result<Option<Vec<T>>>,
    ) -> Result<Option<Vec<T>>> {
        let Some(mut all) = read(self, group, name)? else {
            return Ok(None);
        };
        for k in 2.. {
            match read(self, group, &format!("{name}{k}"))? {
                Some(more) => all.extend(more),
                None => break,
            }
        }
        Ok(Some(all))
    }
}

/// The bytes `at..at + n`, or an error naming where the file ends.
fn slice<'a>(bytes: &'a [u8], at: usize, n: usize, what: &str) -> Result<&'a [u8]> {
    at.checked_add(n)
        .and_then(|end| bytes.get(at..end))
        .ok_or_else(|| {
            field_error(
                what,
                format!(
                    "truncated: needs bytes {at}–{} but the file has {}",
                    at.saturating_add(n),
                    bytes.len()
                ),
            )
        })
}

/// The parameter section from byte `start` up to `end`: groups and
/// parameters, each record's offset moving strictly forward.
fn read_params(bytes: &[u8], start: usize, end: usize, p: Processor) -> Result<Params> {
    let section = &bytes[..end.min(bytes.len())];
    let mut groups: HashMap<u8, String> = HashMap::new();
    let mut found: Vec<(u8, String, Param)> = Vec::new();
    let mut at = start + 4;
    while at + 2 <= section.len() {
        let length = section[at] as i8;
        let id = section[at + 1] as i8;
        if length == 0 || id == 0 {
            break;
        }
        let where_ = format!("parameter section (byte {at})");
        let name_len = usize::from(length.unsigned_abs());
        let name = slice(section, at + 2, name_len, &where_)?;
        let name = String::from_utf8_lossy(name).trim().to_ascii_uppercase();
        let offset_at = at + 2 + name_len;
        let offset = p.u16(
            slice(section, offset_at, 2, &where_)?
                .try_into()
                .unwrap_or([0; 2]),
        );
        let body = offset_at + 2;
        if id < 0 {
            groups.insert(id.unsigned_abs(), name);
        } else {
            let param = read_param(section, body, p, &format!("parameter {name} (byte {at})"))?;
            found.push((id as u8, name, param));
        }
        if offset == 0 {
            break;
        }
        // The offset counts from the offset word itself, so it always moves on.
        at = offset_at + usize::from(offset);
    }
    let mut params = Params::default();
    for (id, name, param) in found {
        let group = groups.get(&id).cloned().unwrap_or_else(|| id.to_string());
        params.by_name.insert(key(&group, &name), param);
    }
    Ok(params)
}

/// One parameter record's type, dimensions and values, from byte `at`.
fn read_param(section: &[u8], at: usize, p: Processor, what: &str) -> Result<Param> {
    let head = slice(section, at, 2, what)?;
    let (kind, ndims) = (head[0] as i8, usize::from(head[1]));
    let dims: Vec<usize> = slice(section, at + 2, ndims, what)?
        .iter()
        .map(|&d| usize::from(d))
        .collect();
    let count = dims
        .iter()
        .try_fold(1usize, |n, &d| n.checked_mul(d))
        .unwrap_or(usize::MAX);
    let size = match kind {
        -1 | 1 => 1,
        2 => 2,
        4 => 4,
        other => {
            return Err(field_error(
                what,
                format!(
                    "data type {other}: expected -1 (text), 1 (byte), 2 (integer) or 4 (float)"
                ),
            ))
        }
    };
    let raw = slice(section, at + 2 + ndims, count.saturating_mul(size), what)?;
    let data = match kind {
        -1 => Data::Char(raw.to_vec()),
        1 => Data::Byte(raw.to_vec()),
        2 => Data::Int(raw.chunks_exact(2).map(|c| p.i16([c[0], c[1]])).collect()),
        _ => Data::Float(
            raw.chunks_exact(4)
                .map(|c| p.f32([c[0], c[1], c[2], c[3]]))
                .collect(),
        ),
    };
    Ok(Param { dims, data })
}

/// The header's layout of the data.
#[derive(Debug, Clone, Copy)]
struct Layout {
    processor: Processor,
    points: usize,
    analog_per_frame: usize,
    first_frame: usize,
    frames: usize,
    float: bool,
    data_start: usize,
    frame_rate: f64,
}

impl Layout {
    fn value_bytes(&self) -> usize {
        if self.float {
            4
        } else {
            2
        }
    }

    fn frame_values(&self) -> usize {
        4 * self.points + self.analog_per_frame
    }
}

/// The header block and the parameter section, checked against the file's length.
fn read_layout(bytes: &[u8]) -> Result<(Layout, Params)> {
    if bytes.len() < BLOCK {
        return Err(field_error(
            "header",
            format!(
                "expected a C3D file (a 512-byte header block at least), got {} bytes",
                bytes.len()
            ),
        ));
    }
    if bytes[1] != KEY {
        return Err(field_error(
            "header",
            format!(
                "byte 2 is 0x{:02x}, expected 0x50 (every C3D file's key): not a C3D file",
                bytes[1]
            ),
        ));
    }
    let param_block = usize::from(bytes[0]);
    let param_start = param_block.saturating_sub(1) * BLOCK;
    if param_block < 2 || param_start + BLOCK > bytes.len() {
        return Err(field_error(
            "header",
            format!("the parameter section starts at block {param_block}: expected a block from 2 within the file's {} blocks", bytes.len().div_ceil(BLOCK)),
        ));
    }
    let processor = match bytes[param_start + 3] {
        84 => Processor::Intel,
        85 => Processor::Dec,
        86 => Processor::Mips,
        other => {
            return Err(field_error(
                "parameter section",
                format!("processor type {other}: expected 84 (Intel), 85 (DEC) or 86 (MIPS)"),
            ))
        }
    };
    let word = |i: usize| usize::from(processor.u16([bytes[2 * i], bytes[2 * i + 1]]));
    let float_at = |i: usize| processor.f32([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    let data_block = word(8);
    if data_block <= param_block {
        return Err(field_error(
            "header",
            format!("the data start at block {data_block}, not after the parameters' block {param_block}"),
        ));
    }
    let data_start = (data_block - 1) * BLOCK;
    let params = read_params(bytes, param_start, data_start, processor)?;
    let (first, last) = (word(3), word(4));
    if first == 0 || last < first {
        return Err(field_error(
            "header",
            format!(
                "frames {first} to {last}: expected a first frame from 1 and a last one after it"
            ),
        ));
    }
    let mut frames = last - first + 1;
    // More than 65535 frames do not fit the header's words.
    if let Some(f) = params.count("POINT", "FRAMES").ok().flatten() {
        frames = frames.max(f);
    }
    let frame_rate = f64::from(float_at(20));
    if !(frame_rate.is_finite() && frame_rate > 0.0) {
        return Err(field_error(
            "header",
            format!("frame rate {frame_rate} Hz: expected a rate > 0"),
        ));
    }
    let layout = Layout {
        processor,
        points: word(1),
        analog_per_frame: word(2),
        first_frame: first,
        frames,
        float: float_at(12) < 0.0,
        data_start,
        frame_rate,
    };
    Ok((layout, params))
}

/// The analog channels: how many, samples per frame, and each channel's
/// conversion to real units.
struct Analog {
    channels: usize,
    per_frame: usize,
    rate_hz: f64,
    labels: Vec<String>,
    scales: Vec<f64>,
    offsets: Vec<f64>,
    units: Vec<String>,
    gen_scale: f64,
    unsigned: bool,
}

fn read_analog(layout: &Layout, params: &Params) -> Result<Analog> {
    let channels = params.count("ANALOG", "USED")?.unwrap_or(0);
    if channels == 0 || layout.analog_per_frame == 0 {
        return Err(field_error(
            "ANALOG:USED",
            "the file has no analog channels: expected force-plate channels",
        ));
    }
    if layout.analog_per_frame % channels != 0 {
        return Err(field_error(
            "ANALOG:USED",
            format!(
                "{channels} channels do not divide the header's {} analog samples per frame",
                layout.analog_per_frame
            ),
        ));
    }
    let per_frame = layout.analog_per_frame / channels;
    let rate_hz = layout.frame_rate * per_frame as f64;
    if let Some(rate) = params
        .numbers("ANALOG", "RATE")?
        .and_then(|v| v.first().copied())
    {
        if (rate - rate_hz).abs() > 1e-3 * rate_hz {
            return Err(field_error(
                "ANALOG:RATE",
                format!("{rate} Hz, but the header's {} Hz × {per_frame} samples per frame make {rate_hz} Hz", layout.frame_rate),
            ));
        }
    }
    let numbers = |name: &str| params.joined("ANALOG", name, Params::numbers);
    let gen_scale = match params.numbers("ANALOG", "GEN_SCALE")? {
        Some(v) => v.first().copied().unwrap_or(1.0),
        None => 1.0,
    };
    if !(gen_scale.is_finite() && gen_scale != 0.0) {
        return Err(field_error(
            "ANALOG:GEN_SCALE",
            format!("{gen_scale}: expected a finite, non-zero scale"),
        ));
    }
    let format = params.strings("ANALOG", "FORMAT")?.unwrap_or_default();
    let unsigned = format
        .first()
        .is_some_and(|f| f.eq_ignore_ascii_case("UNSIGNED"));
    // OFFSET is signed, or unsigned with FORMAT UNSIGNED (the spec; ezc3d
    // reads |OFFSET| instead, which agrees wherever offsets are ≥ 0).
    let mut offsets = numbers("OFFSET")?.unwrap_or_default();
    if unsigned {
        offsets
            .iter_mut()
            .for_each(|o| *o = f64::from(*o as i16 as u16));
    }
    Ok(Analog {
        channels,
        per_frame,
        rate_hz,
        labels: params
            .joined("ANALOG", "LABELS", Params::strings)?
            .unwrap_or_default(),
        scales: numbers("SCALE")?.unwrap_or_default(),
        offsets,
        units: params
            .joined("ANALOG", "UNITS", Params::strings)?
            .unwrap_or_default(),
        gen_scale,
        unsigned,
    })
}

impl Analog {
    /// Channel `c` (0-based) named for messages: `channel 3 'Fz1'`.
    fn name(&self, c: usize) -> String {
        match self.labels.get(c).filter(|l| !l.is_empty()) {
            Some(l) => format!("channel {} '{l}'", c + 1),
            None => format!("channel {}", c + 1),
        }
    }

    /// The factor from raw to N of channel `c`, and its offset: its scale
    /// (finite, non-zero) and unit (N, kN, lbf) checked.
    fn conversion(&self, c: usize) -> Result<(f64, f64)> {
        let scale = *self.scales.get(c).ok_or_else(|| {
            field_error(
                "ANALOG:SCALE",
                format!(
                    "{} has no scale: ANALOG:SCALE holds {} values for {} channels (ANALOG:USED); expected one per channel",
                    self.name(c),
                    self.scales.len(),
                    self.channels
                ),
            )
        })?;
        if !(scale.is_finite() && scale != 0.0) {
            return Err(field_error(
                "ANALOG:SCALE",
                format!(
                    "{} has scale {scale}: expected a finite, non-zero scale",
                    self.name(c)
                ),
            ));
        }
        let unit = self.units.get(c).map(String::as_str).unwrap_or("");
        let to_newtons = match unit.to_ascii_lowercase().as_str() {
            "n" => 1.0,
            "kn" => 1000.0,
            "lbf" => NEWTONS_PER_LBF,
            _ => {
                return Err(field_error(
                    "ANALOG:UNITS",
                    format!(
                        "{} is in '{unit}': expected a force unit, N, kN or lbf",
                        self.name(c)
                    ),
                ))
            }
        };
        let offset = self.offsets.get(c).copied().unwrap_or(0.0);
        Ok((scale * self.gen_scale * to_newtons, offset))
    }
}

/// One force plate: its channels' weights in the vertical ground reaction.
struct Plate {
    /// (0-based analog channel, N of vertical reaction per N on the channel).
    terms: Vec<(usize, f64)>,
}

/// The lab's upward axis from `POINT:Y_SCREEN` (`+Z`, `-Y`, …), default +Z.
fn lab_up(params: &Params) -> Result<[f64; 3]> {
    let screen = params.strings("POINT", "Y_SCREEN")?.unwrap_or_default();
    let text = screen
        .first()
        .map(|s| s.to_ascii_uppercase())
        .unwrap_or_default();
    let (sign, axis) = match text.as_bytes() {
        [b'+', a] => (1.0, *a),
        [b'-', a] => (-1.0, *a),
        _ => (1.0, b'Z'),
    };
    let mut up = [0.0; 3];
    match axis {
        b'X' => up[0] = sign,
        b'Y' => up[1] = sign,
        _ => up[2] = sign,
    }
    Ok(up)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n.is_finite() && n > 1e-9).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// The plate's axes in the lab frame from its four corners (x from corner
/// 2 to 1, y from 4 to 1, z = x × y, y re-made square to them).
fn plate_axes(corners: &[f64], k: usize) -> Result<[[f64; 3]; 3]> {
    let c = |i: usize| [corners[3 * i], corners[3 * i + 1], corners[3 * i + 2]];
    let bad = || {
        field_error(
            "FORCE_PLATFORM:CORNERS",
            format!("plate {k}'s corners do not span a plate: expected the four corners of its top, 3 coordinates each"),
        )
    };
    let x = unit(sub(c(0), c(1))).ok_or_else(bad)?;
    let y = sub(c(0), c(3));
    let z = unit(cross(x, y)).ok_or_else(bad)?;
    Ok([x, cross(z, x), z])
}

/// Per plate, the analog channels and weights of its vertical ground reaction.
fn read_plates(params: &Params, analog: &Analog) -> Result<Vec<Plate>> {
    let used = params.count("FORCE_PLATFORM", "USED")?.unwrap_or(0);
    if used == 0 {
        return Err(field_error(
            "FORCE_PLATFORM:USED",
            "the file has no force plate (FORCE_PLATFORM:USED missing or 0): expected one or more",
        ));
    }
    let need = |name: &str, per: usize| -> Result<Vec<f64>> {
        let v = params
            .numbers("FORCE_PLATFORM", name)?
            .ok_or_else(|| field_error(key("FORCE_PLATFORM", name), format!("missing: expected {per} values per plate for the {used} plates of FORCE_PLATFORM:USED")))?;
        if v.len() < per * used || v.iter().any(|x| !x.is_finite()) {
            return Err(field_error(
                key("FORCE_PLATFORM", name),
                format!("holds {} values: expected {per} finite values per plate for the {used} plates of FORCE_PLATFORM:USED", v.len()),
            ));
        }
        Ok(v)
    };
    let types = need("TYPE", 1)?;
    let corners = need("CORNERS", 12)?;
    need("ORIGIN", 3)?;
    let channel_param = params.get("FORCE_PLATFORM", "CHANNEL");
    let per_plate = channel_param
        .and_then(|p| p.dims.first().copied())
        .unwrap_or(6);
    let channels = need("CHANNEL", per_plate)?;
    let up = lab_up(params)?;
    let cal = params.numbers("FORCE_PLATFORM", "CAL_MATRIX")?;
    (0..used)
        .map(|i| {
            let k = i + 1;
            let kind = types[i];
            let ch = &channels[i * per_plate..(i + 1) * per_plate];
            let width = if kind == 3.0 { 8 } else { 6 };
            if !matches!(kind as i64, 1..=4) || kind.fract() != 0.0 {
                return Err(field_error(
                    "FORCE_PLATFORM:TYPE",
                    format!("plate {k} is of type {kind}: expected 1, 2, 3 or 4"),
                ));
            }
            if per_plate < width {
                return Err(field_error(
                    "FORCE_PLATFORM:CHANNEL",
                    format!("{per_plate} channels per plate: plate {k} (type {kind}) needs {width}"),
                ));
            }
            let index = |j: usize| -> Result<usize> {
                let n = ch[j];
                if n.fract() != 0.0 || n < 1.0 || n as usize > analog.channels {
                    return Err(field_error(
                        "FORCE_PLATFORM:CHANNEL",
                        format!("plate {k}'s channel {} is analog channel {n}: expected 1–{} (ANALOG:USED)", j + 1, analog.channels),
                    ));
                }
                Ok(n as usize - 1)
            };
            let axes = plate_axes(&corners[12 * i..12 * (i + 1)], k)?;
            // The reaction's vertical part per unit of the plate's Fx, Fy, Fz.
            let along: Vec<f64> = axes.iter().map(|a| -dot(*a, up)).collect();
            let mut terms = Vec::new();
            match kind as i64 {
                3 => {
                    // Kistler: Fx = ch1 + ch2, Fy = ch3 + ch4, Fz = ch5 + … + ch8.
                    for (j, component) in [0, 0, 1, 1, 2, 2, 2, 2].into_iter().enumerate() {
                        terms.push((index(j)?, along[component]));
                    }
                }
                4 => {
                    let m = cal.as_deref().filter(|m| m.len() >= 36 * k).ok_or_else(|| {
                        field_error(
                            "FORCE_PLATFORM:CAL_MATRIX",
                            format!("plate {k} is of type 4: expected a 6 × 6 calibration matrix for it"),
                        )
                    })?;
                    // Column-major: row r, column j at 6 j + r; forces are rows 0–2.
                    for j in 0..6 {
                        let w: f64 = (0..3).map(|r| along[r] * m[36 * i + 6 * j + r]).sum();
                        terms.push((index(j)?, w));
                    }
                }
                _ => {
                    for (j, w) in along.iter().enumerate() {
                        terms.push((index(j)?, *w));
                    }
                }
            }
            Ok(Plate { terms })
        })
        .collect()
}

/// The "Foot Strike" and "Foot Off" events, in time order.
fn read_events(params: &Params) -> Result<Vec<GaitEvent>> {
    let used = params.count("EVENT", "USED")?.unwrap_or(0);
    if used == 0 {
        return Ok(Vec::new());
    }
    let times = params.numbers("EVENT", "TIMES")?.unwrap_or_default();
    if times.len() < 2 * used {
        return Err(field_error(
            "EVENT:TIMES",
            format!("holds {} values for {used} events (EVENT:USED): expected a minute and a second for each", times.len()),
        ));
    }
    let labels = params.strings("EVENT", "LABELS")?.unwrap_or_default();
    let contexts = params.strings("EVENT", "CONTEXTS")?.unwrap_or_default();
    let mut events = Vec::new();
    for i in 0..used {
        let label = labels.get(i).map(String::as_str).unwrap_or("");
        let kind = match label.to_ascii_lowercase().as_str() {
            "foot strike" => EventKind::FootStrike,
            "foot off" => EventKind::FootOff,
            _ => continue,
        };
        let time_s = 60.0 * times[2 * i] + times[2 * i + 1];
        if !time_s.is_finite() {
            return Err(field_error(
                "EVENT:TIMES",
                format!(
                    "event {} '{label}' is at {time_s} s: expected a finite time",
                    i + 1
                ),
            ));
        }
        let context = contexts.get(i).map(String::as_str).unwrap_or("");
        let side = Side::parse(context).ok_or_else(|| {
            field_error(
                "EVENT:CONTEXTS",
                format!("event {} '{label}' at {time_s:.3} s has context '{context}': expected Left or Right", i + 1),
            )
        })?;
        events.push(GaitEvent { time_s, side, kind });
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(events)
}

/// Read a C3D file's force plates and gait events. Errors name the
/// parameter (`FORCE_PLATFORM:CHANNEL`, `ANALOG:SCALE`), the header or the
/// data, with what was expected; the caller adds the file.
pub fn read(bytes: &[u8]) -> Result<ForceRecording> {
    let (layout, params) = read_layout(bytes)?;
    let analog = read_analog(&layout, &params)?;
    let plates = read_plates(&params, &analog)?;
    let events = read_events(&params)?;
    let frame_bytes = layout.frame_values() * layout.value_bytes();
    let have = bytes.len().saturating_sub(layout.data_start);
    let need = layout.frames.saturating_mul(frame_bytes);
    if have < need {
        return Err(field_error(
            "data",
            format!(
                "truncated: the data section holds {} of the {} frames the header declares ({have} of {need} bytes from block {}); expected the whole recording",
                have / frame_bytes.max(1),
                layout.frames,
                layout.data_start / BLOCK + 1
            ),
        ));
    }
    let samples = layout.frames * analog.per_frame;
    let start = (layout.first_frame - 1) as f64 / layout.frame_rate;
    let t: Vec<f64> = (0..samples)
        .map(|k| start + k as f64 / analog.rate_hz)
        .collect();
    let mut channel_cache: HashMap<usize, Vec<f64>> = HashMap::new();
    let mut signals = Vec::with_capacity(plates.len());
    for (i, plate) in plates.iter().enumerate() {
        let mut fv = vec![0.0; samples];
        for &(c, w) in &plate.terms {
            if w == 0.0 {
                continue;
            }
            let values = match channel_cache.entry(c) {
                std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(channel(bytes, &layout, &analog, c)?)
                }
            };
            fv.iter_mut()
                .zip(values.iter())
                .for_each(|(f, v)| *f += w * v);
        }
        signals.push(ForceSignal {
            name: format!("plate {}", i + 1),
            fv,
        });
    }
    Ok(ForceRecording {
        format: Format::C3d,
        t,
        rate_hz: analog.rate_hz,
        signals,
        events,
    })
}

/// Analog channel `c`'s samples in N (scale, offset, unit applied); a NaN
/// sample is refused.
fn channel(bytes: &[u8], layout: &Layout, analog: &Analog, c: usize) -> Result<Vec<f64>> {
    let (factor, offset) = analog.conversion(c)?;
    let size = layout.value_bytes();
    let frame_bytes = layout.frame_values() * size;
    let p = layout.processor;
    let mut out = Vec::with_capacity(layout.frames * analog.per_frame);
    for frame in 0..layout.frames {
        let base = layout.data_start + frame * frame_bytes + 4 * layout.points * size;
        for j in 0..analog.per_frame {
            let at = base + (j * analog.channels + c) * size;
            let b = &bytes[at..at + size];
            let raw = match (layout.float, analog.unsigned) {
                (true, _) => f64::from(p.f32([b[0], b[1], b[2], b[3]])),
                (false, true) => f64::from(p.u16([b[0], b[1]])),
                (false, false) => f64::from(p.i16([b[0], b[1]])),
            };
            if !raw.is_finite() {
                let time = (frame * analog.per_frame + j) as f64 / analog.rate_hz
                    + (layout.first_frame - 1) as f64 / layout.frame_rate;
                return Err(field_error(
                    format!("ANALOG {}", analog.name(c)),
                    format!("the sample at {time:.4} s (frame {}) is {raw}, C3D's mark of an invalid sample: expected a measured force (fill or cut the gap)", layout.first_frame + frame),
                ));
            }
            out.push((raw - offset) * factor);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::c3d_write::{c3d_bytes, level_plate, C3dSpec, Channel, Event};
    use super::*;

    /// Two plates at 100 Hz × 10 samples per frame; plate 2's Fz in kN with
    /// an offset; a left strike and off.
    fn spec() -> C3dSpec {
        let n = 300;
        let load = |k: usize| if (100..200).contains(&k) { 700.0 } else { 0.0 };
        let mut channels = Vec::new();
        for p in 0..2 {
            for (j, name) in ["Fx", "Fy", "Fz", "Mx", "My", "Mz"].iter().enumerate() {
                let kilo = p == 1 && j == 2;
                channels.push(Channel {
                    label: format!("{name}{}", p + 1),
                    unit: if kilo {
                        "kN"
                    } else if j < 3 {
                        "N"
                    } else {
                        "Nmm"
                    }
                    .into(),
                    scale: if kilo { 0.002 } else { 0.5 },
                    offset: if kilo { 12 } else { 0 },
                    values: (0..n)
                        .map(|k| match (j, p) {
                            (2, 0) => load(k),
                            (2, 1) => 0.001 * load(k + 50),
                            _ => 0.0,
                        })
                        .collect(),
                });
            }
        }
        C3dSpec {
            frame_rate: 100.0,
            per_frame: 10,
            gen_scale: 2.0,
            channels,
            plates: vec![
                level_plate([1, 2, 3, 4, 5, 6], (0.0, 500.0), (0.0, 600.0)),
                level_plate([7, 8, 9, 10, 11, 12], (500.0, 1000.0), (0.0, 600.0)),
            ],
            events: vec![
                Event {
                    time_s: 0.1,
                    side: Some(Side::Left),
                    kind: EventKind::FootStrike,
                },
                Event {
                    time_s: 0.2,
                    side: Some(Side::Left),
                    kind: EventKind::FootOff,
                },
            ],
        }
    }

    #[test]
    fn scales_offsets_units_and_corners_give_the_vertical_reaction_in_newtons() {
        let r = read(&c3d_bytes(&spec())).unwrap();
        assert_eq!(r.rate_hz, 1000.0);
        assert_eq!(r.t.len(), 300);
        assert_eq!(r.signals.len(), 2);
        assert!(
            (r.signals[0].fv[150] - 700.0).abs() < 1e-3,
            "{}",
            r.signals[0].fv[150]
        );
        assert!(r.signals[0].fv[50].abs() < 1e-6);
        // Plate 2 in kN, offset 12: 0.7 kN read back as 700 N, 50 samples earlier.
        assert!(
            (r.signals[1].fv[60] - 700.0).abs() < 1e-2,
            "{}",
            r.signals[1].fv[60]
        );
        assert_eq!(r.events.len(), 2);
        assert_eq!(r.events[1].kind, EventKind::FootOff);
        assert!((r.events[1].time_s - 0.2).abs() < 1e-6);
        assert!((r.t[1] - 0.001).abs() < 1e-12);
    }

    #[test]
    fn a_plate_whose_corners_turn_its_z_axis_up_reads_the_channel_negated() {
        let mut s = spec();
        let c = s.plates[0].corners;
        s.plates[0].corners = [c[1], c[0], c[3], c[2]];
        let r = read(&c3d_bytes(&s)).unwrap();
        assert!((r.signals[0].fv[150] + 700.0).abs() < 1e-3);
    }

    #[test]
    fn bad_files_name_the_parameter_and_what_was_expected() {
        let err = |s: &C3dSpec| read(&c3d_bytes(s)).unwrap_err().to_string();
        let mut s = spec();
        s.channels[2].unit = "V".into();
        assert!(
            err(&s).contains("ANALOG:UNITS") && err(&s).contains("channel 3 'Fz1'"),
            "{}",
            err(&s)
        );
        let mut s = spec();
        s.channels[8].values[42] = f64::NAN;
        let e = err(&s);
        assert!(
            e.contains("channel 9 'Fz2'") && e.contains("invalid sample"),
            "{e}"
        );
        let mut s = spec();
        s.events[0].side = None;
        assert!(err(&s).contains("EVENT:CONTEXTS"), "{}", err(&s));
        let mut s = spec();
        s.plates[1].channels[2] = 13;
        assert!(
            err(&s).contains("analog channel 13") && err(&s).contains("1–12"),
            "{}",
            err(&s)
        );
        let mut s = spec();
        s.plates.clear();
        assert!(err(&s).contains("no force plate"), "{}", err(&s));
        let mut bytes = c3d_bytes(&spec());
        bytes.truncate(bytes.len() - 3000);
        let e = read(&bytes).unwrap_err().to_string();
        assert!(
            e.contains("truncated") && e.contains("of the 30 frames"),
            "{e}"
        );
        let rename = |from: &[u8], to: &[u8]| {
            let mut b = c3d_bytes(&spec());
            let at = b.windows(from.len()).position(|w| w == from).unwrap();
            b[at..at + to.len()].copy_from_slice(to);
            read(&b).unwrap_err().to_string()
        };
        // A record is its name's length, its group's id (FORCE_PLATFORM 3, ANALOG 2), its name.
        let e = rename(b"\x07\x03CHANNEL", b"\x07\x03CHANNEX");
        assert!(
            e.contains("FORCE_PLATFORM:CHANNEL") && e.contains("missing"),
            "{e}"
        );
        let e = rename(b"\x05\x02SCALE", b"\x05\x02SCALX");
        assert!(e.contains("has no scale"), "{e}");
        let mut b = c3d_bytes(&spec());
        b[1] = 0;
        assert!(read(&b).unwrap_err().to_string().contains("not a C3D file"));
    }

    #[test]
    fn random_damage_is_refused_or_read_never_panics() {
        let good = c3d_bytes(&spec());
        let mut state = 12345u64;
        for _ in 0..400 {
            let mut b = good.clone();
            for _ in 0..4 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let at = (state >> 33) as usize % 1536;
                b[at] = (state >> 20) as u8;
            }
            let _ = read(&b);
        }
    }
}
