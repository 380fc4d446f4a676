//! Writing force-plate C3D files (Intel byte order, float samples, no
//! markers): the synthetic cohort's recordings and test files. What
//! [`super::c3d`] reads, by the same specification; the reader is also
//! checked against files ezc3d writes (python/tests).

use super::forces::{EventKind, Side};

/// One analog channel: its label, unit, scale and offset, and its real values.
#[derive(Debug, Clone)]
pub struct Channel {
    /// `ANALOG:LABELS`.
    pub label: String,
    /// `ANALOG:UNITS` (`N`, `kN`, `lbf`, …).
    pub unit: String,
    /// `ANALOG:SCALE`: real = (raw − offset) × scale × the general scale.
    pub scale: f64,
    /// `ANALOG:OFFSET`.
    pub offset: i16,
    /// Values in `unit`, one per analog sample.
    pub values: Vec<f64>,
}

/// One force plate: `FORCE_PLATFORM` `TYPE`, `CHANNEL` (1-based), `CORNERS`, `ORIGIN`.
#[derive(Debug, Clone)]
pub struct PlateSpec {
    /// `TYPE` (2: Fx Fy Fz Mx My Mz).
    pub kind: i16,
    /// Its six analog channels, 1-based.
    pub channels: [i16; 6],
    /// Its corners in the lab, mm: (+x,+y), (−x,+y), (−x,−y), (+x,−y) of the plate.
    pub corners: [[f32; 3]; 4],
    /// The plate's origin below its centre, mm.
    pub origin: [f32; 3],
}

/// A gait event.
#[derive(Debug, Clone, Copy)]
pub struct Event {
    /// When, s.
    pub time_s: f64,
    /// Whose foot; `None` writes an empty context.
    pub side: Option<Side>,
    /// Strike or off.
    pub kind: EventKind,
}

/// What a C3D file holds.
#[derive(Debug, Clone)]
pub struct C3dSpec {
    /// Frames per second, Hz.
    pub frame_rate: f64,
    /// Analog samples per channel per frame.
    pub per_frame: usize,
    /// `ANALOG:GEN_SCALE`.
    pub gen_scale: f64,
    /// The channels; each holds frames × `per_frame` values.
    pub channels: Vec<Channel>,
    /// The force plates.
    pub plates: Vec<PlateSpec>,
    /// The events.
    pub events: Vec<Event>,
}

/// A parameter's value as written.
enum Value {
    Int(Vec<i16>, Vec<u8>),
    Float(Vec<f32>, Vec<u8>),
    Text(Vec<String>),
}

/// Parameter records, group by group.
struct Section {
    bytes: Vec<u8>,
}

impl Section {
    fn group(&mut self, id: i8, name: &str) {
        self.bytes.push(name.len() as u8);
        self.bytes.push((-id) as u8);
        self.bytes.extend(name.as_bytes());
        self.bytes.extend(3u16.to_le_bytes());
        self.bytes.push(0);
    }

    fn param(&mut self, id: i8, name: &str, value: Value) {
        let mut body = Vec::new();
        match value {
            Value::Int(v, dims) => {
                body.push(2);
                body.push(dims.len() as u8);
                body.extend(&dims);
                v.iter().for_each(|x| body.extend(x.to_le_bytes()));
            }
            Value::Float(v, dims) => {
                body.push(4);
                body.push(dims.len() as u8);
                body.extend(&dims);
                v.iter().for_each(|x| body.extend(x.to_le_bytes()));
            }
            Value::Text(strings) => {
                let width = strings.iter().map(String::len).max().unwrap_or(0).max(1);
                body.push((-1i8) as u8);
                body.push(2);
                body.push(width as u8);
                body.push(strings.len() as u8);
                for s in &strings {
                    body.extend(format!("{s:<width$}").as_bytes());
                }
            }
        }
        body.push(0);
        self.bytes.push(name.len() as u8);
        self.bytes.push(id as u8);
        self.bytes.extend(name.as_bytes());
        self.bytes.extend(((body.len() + 2) as u16).to_le_bytes());
        self.bytes.extend(body);
    }
}

fn ints(v: Vec<i16>) -> Value {
    let n = v.len() as u8;
    Value::Int(v, vec![n])
}

fn floats(v: Vec<f32>) -> Value {
    let n = v.len() as u8;
    Value::Float(v, vec![n])
}

/// The file's bytes: the header, the parameter section, the analog frames.
pub fn c3d_bytes(spec: &C3dSpec) -> Vec<u8> {
    let samples = spec.channels.first().map_or(0, |c| c.values.len());
    let frames = samples / spec.per_frame.max(1);
    let mut s = Section {
        bytes: vec![1, 80, 0, 84],
    };
    point_and_analog(&mut s, spec, frames);
    plates(&mut s, spec);
    events(&mut s, spec);
    // The last record ends the section (offset 0), then blocks are padded.
    s.bytes.extend([0, 0, 0, 0]);
    let param_blocks = s.bytes.len().div_ceil(512);
    s.bytes.resize(param_blocks * 512, 0);
    s.bytes[2] = param_blocks as u8;
    let mut out = header(spec, frames, 2 + param_blocks);
    out.extend(s.bytes);
    for k in 0..frames * spec.per_frame {
        for c in &spec.channels {
            let raw = c.values[k] / (c.scale * spec.gen_scale) + f64::from(c.offset);
            out.extend((raw as f32).to_le_bytes());
        }
    }
    out.resize(out.len().div_ceil(512) * 512, 0);
    out
}

const POINT: i8 = 1;
const ANALOG: i8 = 2;
const PLATE: i8 = 3;
const EVENT: i8 = 4;

/// The POINT group (no markers) and the ANALOG group: rates, labels,
/// units, scales and offsets.
fn point_and_analog(s: &mut Section, spec: &C3dSpec, frames: usize) {
    let n = spec.channels.len();
    s.group(POINT, "POINT");
    s.param(POINT, "USED", ints(vec![0]));
    s.param(POINT, "RATE", floats(vec![spec.frame_rate as f32]));
    s.param(POINT, "FRAMES", ints(vec![frames as u16 as i16]));
    s.param(POINT, "SCALE", floats(vec![-1.0]));
    s.param(POINT, "Y_SCREEN", Value::Text(vec!["+Z".into()]));
    s.group(ANALOG, "ANALOG");
    s.param(ANALOG, "USED", ints(vec![n as i16]));
    let rate = spec.frame_rate * spec.per_frame as f64;
    s.param(ANALOG, "RATE", floats(vec![rate as f32]));
    s.param(ANALOG, "GEN_SCALE", floats(vec![spec.gen_scale as f32]));
    s.param(
        ANALOG,
        "LABELS",
        Value::Text(spec.channels.iter().map(|c| c.label.clone()).collect()),
    );
    s.param(
        ANALOG,
        "UNITS",
        Value::Text(spec.channels.iter().map(|c| c.unit.clone()).collect()),
    );
    s.param(
        ANALOG,
        "SCALE",
        floats(spec.channels.iter().map(|c| c.scale as f32).collect()),
    );
    s.param(
        ANALOG,
        "OFFSET",
        ints(spec.channels.iter().map(|c| c.offset).collect()),
    );
}

/// The FORCE_PLATFORM group: each plate's type, channels, corners and origin.
fn plates(s: &mut Section, spec: &C3dSpec) {
    s.group(PLATE, "FORCE_PLATFORM");
    let m = spec.plates.len() as u8;
    s.param(PLATE, "USED", ints(vec![m as i16]));
    s.param(
        PLATE,
        "TYPE",
        ints(spec.plates.iter().map(|p| p.kind).collect()),
    );
    s.param(PLATE, "ZERO", ints(vec![1, 0]));
    let channels = spec.plates.iter().flat_map(|p| p.channels).collect();
    s.param(PLATE, "CHANNEL", Value::Int(channels, vec![6, m]));
    let corners = spec
        .plates
        .iter()
        .flat_map(|p| p.corners.into_iter().flatten())
        .collect();
    s.param(PLATE, "CORNERS", Value::Float(corners, vec![3, 4, m]));
    let origins = spec.plates.iter().flat_map(|p| p.origin).collect();
    s.param(PLATE, "ORIGIN", Value::Float(origins, vec![3, m]));
}

/// The EVENT group, when there are events: times (minutes, seconds),
/// labels and contexts.
fn events(s: &mut Section, spec: &C3dSpec) {
    if spec.events.is_empty() {
        return;
    }
    let e = spec.events.len() as u8;
    s.group(EVENT, "EVENT");
    s.param(EVENT, "USED", ints(vec![e as i16]));
    let times = spec
        .events
        .iter()
        .flat_map(|ev| {
            let minutes = (ev.time_s / 60.0).floor();
            [minutes as f32, (ev.time_s - 60.0 * minutes) as f32]
        })
        .collect();
    s.param(EVENT, "TIMES", Value::Float(times, vec![2, e]));
    let label = |k: EventKind| match k {
        EventKind::FootStrike => "Foot Strike",
        EventKind::FootOff => "Foot Off",
    };
    s.param(
        EVENT,
        "LABELS",
        Value::Text(spec.events.iter().map(|ev| label(ev.kind).into()).collect()),
    );
    let context = |ev: &Event| ev.side.map_or(String::new(), |s| s.as_str().to_string());
    s.param(
        EVENT,
        "CONTEXTS",
        Value::Text(spec.events.iter().map(context).collect()),
    );
}

/// The 512-byte header: parameter block 2, the data's first block, the
/// analog samples per frame and the frame rate (Intel byte order).
fn header(spec: &C3dSpec, frames: usize, data_block: usize) -> Vec<u8> {
    let n = spec.channels.len();
    let mut header = vec![0u8; 512];
    header[0] = 2;
    header[1] = 80;
    let word =
        |h: &mut Vec<u8>, i: usize, v: u16| h[2 * i..2 * i + 2].copy_from_slice(&v.to_le_bytes());
    word(&mut header, 2, (n * spec.per_frame) as u16);
    word(&mut header, 3, 1);
    word(&mut header, 4, frames as u16);
    header[12..16].copy_from_slice(&(-1.0f32).to_le_bytes());
    word(&mut header, 8, data_block as u16);
    word(&mut header, 9, spec.per_frame as u16);
    header[20..24].copy_from_slice(&(spec.frame_rate as f32).to_le_bytes());
    header
}

/// A level force plate at `x0`–`x1`, `y0`–`y1` mm whose z axis points down
/// (as AMTI's: a foot's push reads positive Fz).
pub fn level_plate(channels: [i16; 6], x: (f32, f32), y: (f32, f32)) -> PlateSpec {
    PlateSpec {
        kind: 2,
        channels,
        // Plate x along the lab's +X, plate y along −Y: z = x × y is down.
        corners: [
            [x.1, y.0, 0.0],
            [x.0, y.0, 0.0],
            [x.0, y.1, 0.0],
            [x.1, y.1, 0.0],
        ],
        origin: [0.0, 0.0, -40.0],
    }
}
