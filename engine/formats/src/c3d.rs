//! C3D motion-capture files (the format of c3d.org, read by `AnyInputC3D`): the header, the
//! parameter section and the 3D point and analog data.
//!
//! A file is 512-byte blocks: the header block, the parameter blocks (groups and parameters,
//! each a name, a type and an array of values) and the data blocks (per frame the points, each
//! x, y, z and a residual word, then the analog samples). Numbers are in the byte order and
//! float format of the processor that wrote the file: Intel (little-endian IEEE), DEC (VAX
//! floats, little-endian integers) or MIPS (big-endian IEEE). Points are stored as scaled
//! 16-bit integers or as floats; `POINT:SCALE` says which by its sign.
//!
//! Everything is checked against the file's length: a truncated or corrupt file is an error
//! that says what is missing, never a panic.

use std::fmt;

/// The size of a C3D block.
const BLOCK: usize = 512;

/// The key in the second byte of every C3D file.
const C3D_KEY: u8 = 0x50;

/// How the numbers of a file are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// Little-endian IEEE floats (processor type 84).
    Intel,
    /// VAX floats, little-endian integers (85).
    Dec,
    /// Big-endian IEEE floats (86).
    Mips,
}

/// The values of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterValue {
    /// Characters: one string per column of the first dimension, trailing blanks removed
    /// (`POINT:LABELS`).
    Text(Vec<String>),
    /// Bytes, 16-bit integers or floats, flattened with the first dimension fastest.
    Numbers(Vec<f64>),
}

/// One parameter of the parameter section.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Its group's name (`POINT`).
    pub group: String,
    /// Its name (`LABELS`).
    pub name: String,
    /// The dimensions as stored (first fastest); empty for a scalar.
    pub dimensions: Vec<usize>,
    /// The values.
    pub value: ParameterValue,
}

/// A C3D file, read.
#[derive(Debug, Clone, PartialEq)]
pub struct C3d {
    /// The byte order and float format it was written in.
    pub processor: Processor,
    /// The number of the first frame (`Header.FirstFrameNo`).
    pub first_frame: u32,
    /// The number of the last frame (`Header.LastFrameNo`).
    pub last_frame: u32,
    /// Frames per second of the 3D points (`Header.VideoFrameRate`).
    pub frame_rate: f64,
    /// Analog samples per channel in each 3D frame.
    pub analog_per_frame: usize,
    /// The largest gap the header says may be filled by interpolation.
    pub max_gap: u32,
    /// The point labels (`POINT:LABELS`, continued in `LABELS2`, ...), one per point.
    pub labels: Vec<String>,
    /// The point descriptions (`POINT:DESCRIPTIONS`), where given.
    pub descriptions: Vec<String>,
    /// `POINT:UNITS`, where given.
    pub units: Option<String>,
    /// Per point, per frame: the position as stored (scaled for integer data), or `None` where
    /// the residual word marks the sample invalid (a gap).
    pub points: Vec<Vec<Option<[f64; 3]>>>,
    /// The analog labels (`ANALOG:LABELS`), one per channel.
    pub analog_labels: Vec<String>,
    /// Per channel, every sample: `(stored − OFFSET) · SCALE · GEN_SCALE`.
    pub analog: Vec<Vec<f64>>,
    /// Every parameter, in file order.
    pub parameters: Vec<Parameter>,
}

/// Why a C3D file could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct C3dError(pub String);

impl fmt::Display for C3dError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for C3dError {}

fn error<T>(message: impl Into<String>) -> Result<T, C3dError> {
    Err(C3dError(message.into()))
}

/// Reads numbers in one processor's format from a byte slice, with bounds checks.
struct Reader<'a> {
    bytes: &'a [u8],
    processor: Processor,
}

impl Reader<'_> {
    fn slice<const N: usize>(&self, at: usize, what: &str) -> Result<[u8; N], C3dError> {
        match self.bytes.get(at..at + N) {
            Some(bytes) => {
                let mut out = [0; N];
                out.copy_from_slice(bytes);
                Ok(out)
            }
            None => error(format!(
                "the file ends at byte {} inside {what} (byte {at})",
                self.bytes.len()
            )),
        }
    }

    fn i8(&self, at: usize, what: &str) -> Result<i8, C3dError> {
        Ok(self.slice::<1>(at, what)?[0] as i8)
    }

    fn u8(&self, at: usize, what: &str) -> Result<u8, C3dError> {
        Ok(self.slice::<1>(at, what)?[0])
    }

    fn i16(&self, at: usize, what: &str) -> Result<i16, C3dError> {
        let bytes = self.slice::<2>(at, what)?;
        Ok(match self.processor {
            Processor::Mips => i16::from_be_bytes(bytes),
            Processor::Intel | Processor::Dec => i16::from_le_bytes(bytes),
        })
    }

    fn u16(&self, at: usize, what: &str) -> Result<u16, C3dError> {
        Ok(self.i16(at, what)? as u16)
    }

    fn f32(&self, at: usize, what: &str) -> Result<f64, C3dError> {
        let bytes = self.slice::<4>(at, what)?;
        Ok(match self.processor {
            Processor::Intel => f32::from_le_bytes(bytes) as f64,
            Processor::Mips => f32::from_be_bytes(bytes) as f64,
            // A VAX F float is two little-endian 16-bit words, the high one first, with an
            // exponent bias one larger and the binary point one place further left than IEEE:
            // the IEEE float of the swapped words, divided by 4.
            Processor::Dec => {
                let swapped = [bytes[2], bytes[3], bytes[0], bytes[1]];
                if swapped == [0; 4] {
                    0.0
                } else {
                    f32::from_le_bytes(swapped) as f64 / 4.0
                }
            }
        })
    }
}

impl C3d {
    /// Reads a C3D file from its bytes.
    pub fn parse(bytes: &[u8]) -> Result<C3d, C3dError> {
        let (reader, parameter_start) = open(bytes)?;
        let header = Header::read(&reader)?;
        let parameters = read_parameters(&reader, parameter_start)?;
        let lookup = Lookup(&parameters);
        let layout = Layout::new(&header, &lookup, bytes.len())?;
        let (points, analog) = read_frames(&reader, &header, &layout, &lookup)?;
        let point_count = header.point_count;
        let mut labels = lookup.continued("LABELS");
        labels.truncate(point_count);
        // A point without a label gets AnyBody's generated name style (I): L000, L001, ...
        while labels.len() < point_count {
            labels.push(format!("L{:03}", labels.len()));
        }
        let mut descriptions = lookup.continued("DESCRIPTIONS");
        descriptions.truncate(point_count);
        let mut analog_labels = lookup.texts("ANALOG", "LABELS");
        analog_labels.truncate(layout.analog_channels);
        while analog_labels.len() < layout.analog_channels {
            analog_labels.push(format!("A{:03}", analog_labels.len()));
        }
        Ok(C3d {
            processor: reader.processor,
            first_frame: header.first_frame,
            last_frame: layout.last_frame,
            frame_rate: header.frame_rate,
            analog_per_frame: header.analog_per_frame,
            max_gap: header.max_gap,
            labels,
            descriptions,
            units: lookup.texts("POINT", "UNITS").into_iter().next(),
            points,
            analog_labels,
            analog,
            parameters,
        })
    }

    /// The number of frames.
    pub fn frame_count(&self) -> usize {
        (self.last_frame - self.first_frame + 1) as usize
    }

    /// The parameter `group:name` (names compared without case), if the file has it.
    pub fn parameter(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.parameters
            .iter()
            .find(|p| p.group.eq_ignore_ascii_case(group) && p.name.eq_ignore_ascii_case(name))
    }

    /// Writes the file as a processor-independent Intel float C3D (one parameter block per
    /// 512 bytes as needed). Labels and descriptions become `POINT:LABELS` and
    /// `POINT:DESCRIPTIONS`; invalid samples get a residual of −1. The analog channels are
    /// written with `ANALOG:USED` and `ANALOG:LABELS` (scale 1, offset 0), `analog_per_frame`
    /// samples of each per frame. Other parameters are not written. For test fixtures and for
    /// exporting synthetic motion.
    pub fn to_bytes(&self) -> Vec<u8> {
        let frames = self.frame_count();
        let point_count = self.points.len();
        let channels = if self.analog_per_frame == 0 {
            0
        } else {
            self.analog.len()
        };
        let mut parameters = Vec::new();
        let group = |parameters: &mut Vec<u8>, id: i8, name: &str| {
            parameters.push(name.len() as u8);
            parameters.push((-id) as u8);
            parameters.extend_from_slice(name.as_bytes());
            parameters.extend_from_slice(&3i16.to_le_bytes());
            parameters.push(0);
        };
        let parameter =
            |parameters: &mut Vec<u8>, id: i8, name: &str, kind: i8, dims: &[u8], data: &[u8]| {
                parameters.push(name.len() as u8);
                parameters.push(id as u8);
                parameters.extend_from_slice(name.as_bytes());
                let offset = 2 + 1 + 1 + dims.len() + data.len() + 1;
                parameters.extend_from_slice(&(offset as i16).to_le_bytes());
                parameters.push(kind as u8);
                parameters.push(dims.len() as u8);
                parameters.extend_from_slice(dims);
                parameters.extend_from_slice(data);
                parameters.push(0);
            };
        let texts = |values: &[String]| -> (Vec<u8>, Vec<u8>) {
            let width = values.iter().map(String::len).max().unwrap_or(0).max(1);
            let mut data = Vec::new();
            for value in values {
                data.extend_from_slice(value.as_bytes());
                data.resize(data.len() + width - value.len(), b' ');
            }
            (vec![width as u8, values.len() as u8], data)
        };
        group(&mut parameters, 1, "POINT");
        parameter(
            &mut parameters,
            1,
            "USED",
            2,
            &[],
            &(point_count as i16).to_le_bytes(),
        );
        parameter(
            &mut parameters,
            1,
            "SCALE",
            4,
            &[],
            &(-1.0f32).to_le_bytes(),
        );
        parameter(
            &mut parameters,
            1,
            "RATE",
            4,
            &[],
            &(self.frame_rate as f32).to_le_bytes(),
        );
        parameter(
            &mut parameters,
            1,
            "FRAMES",
            2,
            &[],
            &(frames as u16).to_le_bytes(),
        );
        let (dims, data) = texts(&self.labels);
        parameter(&mut parameters, 1, "LABELS", -1, &dims, &data);
        if !self.descriptions.is_empty() {
            let (dims, data) = texts(&self.descriptions);
            parameter(&mut parameters, 1, "DESCRIPTIONS", -1, &dims, &data);
        }
        if let Some(units) = &self.units {
            parameter(
                &mut parameters,
                1,
                "UNITS",
                -1,
                &[units.len() as u8],
                units.as_bytes(),
            );
        }
        if channels > 0 {
            group(&mut parameters, 2, "ANALOG");
            parameter(
                &mut parameters,
                2,
                "USED",
                2,
                &[],
                &(channels as i16).to_le_bytes(),
            );
            let mut labels = self.analog_labels.clone();
            labels.resize_with(channels, || "A".to_owned());
            let (dims, data) = texts(&labels);
            parameter(&mut parameters, 2, "LABELS", -1, &dims, &data);
            parameter(
                &mut parameters,
                2,
                "RATE",
                4,
                &[],
                &((self.frame_rate * self.analog_per_frame as f64) as f32).to_le_bytes(),
            );
        }
        // The last parameter ends the chain with a zero offset.
        let parameter_blocks = (4 + parameters.len()).div_ceil(BLOCK);
        let data_block = 2 + parameter_blocks;
        let mut bytes = vec![0u8; BLOCK * (data_block - 1)];
        bytes[0] = 2;
        bytes[1] = C3D_KEY;
        let mut word = |index: usize, value: &[u8]| {
            let at = 2 * (index - 1);
            bytes[at..at + value.len()].copy_from_slice(value);
        };
        word(2, &(point_count as u16).to_le_bytes());
        word(
            3,
            &((channels * self.analog_per_frame) as u16).to_le_bytes(),
        );
        word(4, &(self.first_frame as u16).to_le_bytes());
        word(5, &(self.last_frame as u16).to_le_bytes());
        word(6, &(self.max_gap as u16).to_le_bytes());
        word(7, &(-1.0f32).to_le_bytes());
        word(9, &(data_block as u16).to_le_bytes());
        word(10, &(self.analog_per_frame as u16).to_le_bytes());
        word(11, &(self.frame_rate as f32).to_le_bytes());
        let start = BLOCK;
        bytes[start] = 1;
        bytes[start + 1] = C3D_KEY;
        bytes[start + 2] = parameter_blocks as u8;
        bytes[start + 3] = 84;
        bytes[start + 4..start + 4 + parameters.len()].copy_from_slice(&parameters);
        for frame in 0..frames {
            for samples in &self.points {
                match samples.get(frame).copied().flatten() {
                    Some(xyz) => {
                        for x in xyz {
                            bytes.extend_from_slice(&(x as f32).to_le_bytes());
                        }
                        bytes.extend_from_slice(&0.0f32.to_le_bytes());
                    }
                    None => {
                        for _ in 0..3 {
                            bytes.extend_from_slice(&0.0f32.to_le_bytes());
                        }
                        bytes.extend_from_slice(&(-1.0f32).to_le_bytes());
                    }
                }
            }
            for sample in 0..self.analog_per_frame {
                for series in self.analog.iter().take(channels) {
                    let value = series
                        .get(frame * self.analog_per_frame + sample)
                        .copied()
                        .unwrap_or(0.0);
                    bytes.extend_from_slice(&(value as f32).to_le_bytes());
                }
            }
        }
        bytes.resize(bytes.len().div_ceil(BLOCK) * BLOCK, 0);
        bytes
    }
}

/// A reader in the file's processor format, after the checks that it is a C3D file at all;
/// and where its parameter section starts.
fn open(bytes: &[u8]) -> Result<(Reader<'_>, usize), C3dError> {
    if bytes.len() < BLOCK {
        return error(format!(
            "{} bytes: too short for a C3D file (the header alone is 512)",
            bytes.len()
        ));
    }
    if bytes[1] != C3D_KEY {
        return error(format!(
            "not a C3D file: byte 2 is {:#04x}, a C3D file has 0x50 there",
            bytes[1]
        ));
    }
    let parameter_start = (bytes[0] as usize).saturating_sub(1) * BLOCK;
    if bytes[0] == 0 || parameter_start + 4 > bytes.len() {
        return error(format!(
            "the header puts the parameters at block {}, past the end of the file",
            bytes[0]
        ));
    }
    let processor = match bytes[parameter_start + 3] {
        84 => Processor::Intel,
        85 => Processor::Dec,
        86 => Processor::Mips,
        other => {
            return error(format!(
                "unknown processor type {other} in the parameter header (84 Intel, 85 DEC, 86 MIPS)"
            ));
        }
    };
    Ok((Reader { bytes, processor }, parameter_start))
}

/// The words of the header block that the data depends on.
struct Header {
    point_count: usize,
    analog_per_frame_total: usize,
    first_frame: u32,
    last_frame: u32,
    max_gap: u32,
    scale: f64,
    data_block: usize,
    analog_per_frame: usize,
    frame_rate: f64,
}

impl Header {
    fn read(reader: &Reader<'_>) -> Result<Header, C3dError> {
        // Header words are numbered from 1, each 16 bits.
        let word = |number: usize| 2 * (number - 1);
        Ok(Header {
            point_count: reader.u16(word(2), "the header")? as usize,
            analog_per_frame_total: reader.u16(word(3), "the header")? as usize,
            first_frame: reader.u16(word(4), "the header")? as u32,
            last_frame: reader.u16(word(5), "the header")? as u32,
            max_gap: reader.u16(word(6), "the header")? as u32,
            scale: reader.f32(word(7), "the header")?,
            data_block: reader.u16(word(9), "the header")? as usize,
            analog_per_frame: reader.u16(word(10), "the header")? as usize,
            frame_rate: reader.f32(word(11), "the header")?,
        })
    }
}

/// The parameters, looked up by group and name (without case).
struct Lookup<'p>(&'p [Parameter]);

impl<'p> Lookup<'p> {
    fn find(&self, group: &str, name: &str) -> Option<&'p Parameter> {
        self.0
            .iter()
            .find(|p| p.group.eq_ignore_ascii_case(group) && p.name.eq_ignore_ascii_case(name))
    }

    fn number(&self, group: &str, name: &str) -> Option<f64> {
        match self.find(group, name).map(|p| &p.value) {
            Some(ParameterValue::Numbers(values)) => values.first().copied(),
            _ => None,
        }
    }

    fn texts(&self, group: &str, name: &str) -> Vec<String> {
        match self.find(group, name).map(|p| &p.value) {
            Some(ParameterValue::Text(values)) => values.clone(),
            _ => Vec::new(),
        }
    }

    /// `POINT:name`: labels past 255 continue in LABELS2, LABELS3, ... (c3d.org).
    fn continued(&self, name: &str) -> Vec<String> {
        let mut all = self.texts("POINT", name);
        for k in 2.. {
            let more = self.texts("POINT", &format!("{name}{k}"));
            if more.is_empty() {
                break;
            }
            all.extend(more);
        }
        all
    }
}

/// Where the data section's values are and how they are stored, checked against the file.
struct Layout {
    last_frame: u32,
    frames: usize,
    scale: f64,
    float_data: bool,
    value_size: usize,
    analog_channels: usize,
    frame_size: usize,
    data_start: usize,
}

impl Layout {
    fn new(header: &Header, lookup: &Lookup<'_>, file_len: usize) -> Result<Layout, C3dError> {
        let (first_frame, mut last_frame) = (header.first_frame, header.last_frame);
        // A header that overflowed its 16-bit frame count keeps the true count in POINT:FRAMES
        // (unsigned) or TRIAL:ACTUAL_END_FIELD (two words).
        if let Some(frames) = lookup.number("POINT", "FRAMES") {
            let frames = (frames as i64).rem_euclid(65536) as u32;
            if frames > last_frame.saturating_sub(first_frame) + 1 && first_frame > 0 {
                last_frame = first_frame + frames - 1;
            }
        }
        if last_frame < first_frame {
            return error(format!(
                "the header's last frame {last_frame} is before its first frame {first_frame}"
            ));
        }
        let frames = (last_frame - first_frame + 1) as usize;
        let scale = lookup.number("POINT", "SCALE").unwrap_or(header.scale);
        let float_data = scale < 0.0;
        let value_size = if float_data { 4 } else { 2 };
        let (point_count, analog_total) = (header.point_count, header.analog_per_frame_total);
        let analog_channels = analog_total
            .checked_div(header.analog_per_frame)
            .unwrap_or(0);
        let frame_size = value_size * (4 * point_count + analog_total);
        let data_start = header.data_block.saturating_sub(1) * BLOCK;
        if header.data_block == 0 {
            return error("the header gives no data block");
        }
        let needed = data_start + frames * frame_size;
        if needed > file_len {
            return error(format!(
                "{frames} frames of {point_count} points and {analog_total} analog samples need {needed} bytes; the file has {file_len}"
            ));
        }
        let frame_rate = header.frame_rate;
        if !(frame_rate.is_finite() && frame_rate > 0.0) {
            return error(format!(
                "the header's frame rate {frame_rate} is not positive"
            ));
        }
        Ok(Layout {
            last_frame,
            frames,
            scale,
            float_data,
            value_size,
            analog_channels,
            frame_size,
            data_start,
        })
    }
}

/// Per point the samples of every frame, and per analog channel every sample.
type Samples = (Vec<Vec<Option<[f64; 3]>>>, Vec<Vec<f64>>);

/// The data section: the points of each frame, then its analog samples.
fn read_frames(
    reader: &Reader<'_>,
    header: &Header,
    layout: &Layout,
    lookup: &Lookup<'_>,
) -> Result<Samples, C3dError> {
    let Layout {
        frames,
        float_data,
        value_size,
        analog_channels,
        ..
    } = *layout;
    let value = |at: usize, what: &str| -> Result<f64, C3dError> {
        if float_data {
            reader.f32(at, what)
        } else {
            Ok(reader.i16(at, what)? as f64)
        }
    };
    let point_scale = if float_data { 1.0 } else { layout.scale };
    let (point_count, analog_per_frame) = (header.point_count, header.analog_per_frame);
    let mut points = vec![Vec::with_capacity(frames); point_count];
    let analog_scales = numbers_of(lookup.find("ANALOG", "SCALE"));
    let analog_offsets = numbers_of(lookup.find("ANALOG", "OFFSET"));
    let general_scale = lookup.number("ANALOG", "GEN_SCALE").unwrap_or(1.0);
    let mut analog = vec![Vec::with_capacity(frames * analog_per_frame); analog_channels];
    for frame in 0..frames {
        let start = layout.data_start + frame * layout.frame_size;
        for (point, samples) in points.iter_mut().enumerate() {
            let at = start + point * 4 * value_size;
            let residual = value(at + 3 * value_size, "the point data")?;
            // The residual word: negative marks an invalid sample (c3d.org); in float
            // files the word is a float holding the same 16-bit integer.
            let valid = residual >= 0.0;
            let xyz = [
                value(at, "the point data")? * point_scale,
                value(at + value_size, "the point data")? * point_scale,
                value(at + 2 * value_size, "the point data")? * point_scale,
            ];
            samples.push((valid && xyz.iter().all(|x| x.is_finite())).then_some(xyz));
        }
        let analog_start = start + 4 * point_count * value_size;
        for sample in 0..analog_per_frame {
            for (channel, series) in analog.iter_mut().enumerate() {
                let at = analog_start + (sample * analog_channels + channel) * value_size;
                let stored = value(at, "the analog data")?;
                let offset = analog_offsets.get(channel).copied().unwrap_or(0.0);
                let channel_scale = analog_scales.get(channel).copied().unwrap_or(1.0);
                series.push((stored - offset) * channel_scale * general_scale);
            }
        }
    }
    Ok((points, analog))
}

fn numbers_of(parameter: Option<&Parameter>) -> Vec<f64> {
    match parameter.map(|p| &p.value) {
        Some(ParameterValue::Numbers(values)) => values.clone(),
        _ => Vec::new(),
    }
}

/// The groups and parameters from the parameter section at byte `start`.
fn read_parameters(reader: &Reader<'_>, start: usize) -> Result<Vec<Parameter>, C3dError> {
    let blocks = reader.u8(start + 2, "the parameter header")? as usize;
    let end = (start + blocks.max(1) * BLOCK).min(reader.bytes.len());
    let mut groups: Vec<(i8, String)> = Vec::new();
    let mut pending: Vec<(i8, Parameter)> = Vec::new();
    let mut at = start + 4;
    while at + 2 <= end {
        let length = reader.i8(at, "a parameter name")?;
        let id = reader.i8(at + 1, "a parameter's group")?;
        if length == 0 || id == 0 {
            break;
        }
        let length = length.unsigned_abs() as usize;
        let name_bytes = reader.bytes.get(at + 2..at + 2 + length).ok_or_else(|| {
            C3dError(format!(
                "the parameter section ends inside a name (byte {at})"
            ))
        })?;
        let name = String::from_utf8_lossy(name_bytes).trim().to_owned();
        let next_at = at + 2 + length;
        let offset = reader.i16(next_at, "a parameter's offset")?;
        if id < 0 {
            groups.push((-id, name));
        } else {
            let kind = reader.i8(next_at + 2, "a parameter's type")?;
            let rank = reader.u8(next_at + 3, "a parameter's dimensions")? as usize;
            let mut dimensions = Vec::with_capacity(rank);
            for k in 0..rank {
                dimensions.push(reader.u8(next_at + 4 + k, "a parameter's dimensions")? as usize);
            }
            let Some(count) = dimensions
                .iter()
                .try_fold(1usize, |count, &d| count.checked_mul(d))
                .filter(|&count| count <= reader.bytes.len())
            else {
                return error(format!("parameter {name}: its dimensions exceed the file"));
            };
            let data = next_at + 4 + rank;
            let size = kind.unsigned_abs() as usize;
            if !matches!(kind, -1 | 1 | 2 | 4) {
                return error(format!(
                    "parameter {name}: unknown type {kind} (−1 text, 1 byte, 2 integer, 4 float)"
                ));
            }
            if data + count * size > reader.bytes.len() {
                return error(format!(
                    "parameter {name}: its values run past the end of the file"
                ));
            }
            let value = match kind {
                -1 => {
                    let raw = &reader.bytes[data..data + count];
                    let width = dimensions.first().copied().unwrap_or(count).max(1);
                    let text = |chunk: &[u8]| {
                        String::from_utf8_lossy(chunk)
                            .trim_end_matches([' ', '\0'])
                            .to_owned()
                    };
                    if rank <= 1 {
                        ParameterValue::Text(vec![text(raw)])
                    } else {
                        ParameterValue::Text(raw.chunks(width).map(text).collect())
                    }
                }
                1 => ParameterValue::Numbers(
                    reader.bytes[data..data + count]
                        .iter()
                        .map(|&b| b as f64)
                        .collect(),
                ),
                2 => ParameterValue::Numbers(
                    (0..count)
                        .map(|k| reader.i16(data + 2 * k, "a parameter").map(f64::from))
                        .collect::<Result<_, _>>()?,
                ),
                _ => ParameterValue::Numbers(
                    (0..count)
                        .map(|k| reader.f32(data + 4 * k, "a parameter"))
                        .collect::<Result<_, _>>()?,
                ),
            };
            pending.push((
                id,
                Parameter {
                    group: String::new(),
                    name,
                    dimensions,
                    value,
                },
            ));
        }
        if offset <= 0 {
            break;
        }
        at = next_at + offset as usize;
    }
    Ok(pending
        .into_iter()
        .map(|(id, mut parameter)| {
            parameter.group = groups
                .iter()
                .find(|(group, _)| *group == id)
                .map(|(_, name)| name.clone())
                .unwrap_or_default();
            parameter
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(frames: usize) -> C3d {
        let points = vec![
            (0..frames)
                .map(|k| {
                    let phase = k as f64 / 10.0;
                    Some([phase.cos(), phase.sin(), 0.25])
                })
                .collect(),
            (0..frames)
                .map(|k| (k % 7 != 3).then_some([k as f64 * 0.5, -1.0, 2.0]))
                .collect(),
        ];
        C3d {
            processor: Processor::Intel,
            first_frame: 1,
            last_frame: frames as u32,
            frame_rate: 50.0,
            analog_per_frame: 0,
            max_gap: 10,
            labels: vec!["Tip".into(), "Heel".into()],
            descriptions: vec!["the tip".into(), "the heel".into()],
            units: Some("m".into()),
            points,
            analog_labels: Vec::new(),
            analog: Vec::new(),
            parameters: Vec::new(),
        }
    }

    #[test]
    fn a_written_file_reads_back() {
        let original = circle(120);
        let read = C3d::parse(&original.to_bytes()).expect("reads");
        assert_eq!(read.first_frame, 1);
        assert_eq!(read.last_frame, 120);
        assert_eq!(read.frame_rate, 50.0);
        assert_eq!(read.labels, original.labels);
        assert_eq!(read.descriptions, original.descriptions);
        assert_eq!(read.units.as_deref(), Some("m"));
        for (read, written) in read.points.iter().zip(&original.points) {
            for (a, b) in read.iter().zip(written) {
                match (a, b) {
                    (Some(a), Some(b)) => {
                        for k in 0..3 {
                            assert!((a[k] - b[k]).abs() < 1e-6 * b[k].abs().max(1.0));
                        }
                    }
                    (None, None) => {}
                    other => panic!("validity differs: {other:?}"),
                }
            }
        }
    }

    #[test]
    fn written_analog_channels_read_back() {
        let mut original = circle(30);
        original.analog_per_frame = 4;
        original.analog_labels = vec!["Fx1".into(), "Fz1".into()];
        original.analog = vec![
            (0..120).map(|k| k as f64 * 0.5).collect(),
            (0..120).map(|k| -(k as f64)).collect(),
        ];
        let read = C3d::parse(&original.to_bytes()).expect("reads");
        assert_eq!(read.analog_per_frame, 4);
        assert_eq!(read.analog_labels, original.analog_labels);
        assert_eq!(read.analog, original.analog);
        assert_eq!(read.points[0].len(), 30);
    }

    /// An integer file of a big-endian (MIPS) processor, built byte by byte.
    #[test]
    fn integer_data_of_a_big_endian_file_are_scaled() {
        let mut bytes = vec![0u8; 3 * BLOCK];
        bytes[0] = 2;
        bytes[1] = C3D_KEY;
        let put = |bytes: &mut Vec<u8>, at: usize, value: &[u8]| {
            bytes[at..at + value.len()].copy_from_slice(value)
        };
        put(&mut bytes, 2, &1u16.to_be_bytes()); // one point
        put(&mut bytes, 6, &1u16.to_be_bytes()); // first frame
        put(&mut bytes, 8, &2u16.to_be_bytes()); // last frame
        put(&mut bytes, 12, &0.5f32.to_be_bytes()); // integer data, scale 0.5
        put(&mut bytes, 16, &3u16.to_be_bytes()); // data in block 3
        put(&mut bytes, 20, &10.0f32.to_be_bytes());
        bytes[BLOCK + 2] = 1;
        bytes[BLOCK + 3] = 86;
        // Group POINT and its SCALE.
        let mut at = BLOCK + 4;
        let section: Vec<u8> = [
            vec![5, (-1i8) as u8],
            b"POINT".to_vec(),
            3i16.to_be_bytes().to_vec(),
            vec![0],
            vec![5, 1],
            b"SCALE".to_vec(),
            9i16.to_be_bytes().to_vec(),
            vec![4, 0],
            0.5f32.to_be_bytes().to_vec(),
            vec![0],
            vec![0, 0],
        ]
        .concat();
        put(&mut bytes, at, &section);
        at = 2 * BLOCK;
        for (frame, residual) in [(0i16, 0i16), (1, -1)] {
            for value in [10 + frame, 20, -30, residual] {
                put(&mut bytes, at, &value.to_be_bytes());
                at += 2;
            }
        }
        let read = C3d::parse(&bytes).expect("reads");
        assert_eq!(read.processor, Processor::Mips);
        assert_eq!(read.points[0][0], Some([5.0, 10.0, -15.0]));
        assert_eq!(read.points[0][1], None);
        assert_eq!(read.labels, vec!["L000"]);
    }

    #[test]
    fn dec_floats_are_converted() {
        // 1.0 as a VAX F float: the words of IEEE 4.0 (0x40800000), high word first.
        let bytes = [0x80, 0x40, 0x00, 0x00];
        let reader = Reader {
            bytes: &bytes,
            processor: Processor::Dec,
        };
        assert_eq!(reader.f32(0, "a test").expect("four bytes"), 1.0);
    }

    #[test]
    fn broken_files_are_errors_not_panics() {
        assert!(C3d::parse(b"short").is_err());
        let mut wrong_key = vec![0u8; BLOCK];
        wrong_key[0] = 2;
        assert!(
            C3d::parse(&wrong_key)
                .unwrap_err()
                .0
                .contains("not a C3D file")
        );
        let full = circle(40).to_bytes();
        for cut in [513, 700, 1100, 2 * BLOCK + 100] {
            let message = C3d::parse(&full[..cut]).expect_err("truncated").0;
            assert!(!message.is_empty());
        }
        // Every single corrupted byte of the header and parameters either reads or errs.
        for at in 0..2 * BLOCK {
            let mut bent = full.clone();
            bent[at] ^= 0xa5;
            let _ = C3d::parse(&bent);
        }
    }
}
