//! Biovision hierarchy (BVH) files: a skeleton and its motion, as text.
//!
//! The `HIERARCHY` section nests one `ROOT` and its `JOINT`s in braces; each joint has an
//! `OFFSET x y z` (its origin in its parent's frame) and `CHANNELS n name...` (the values a
//! frame gives it, in that order: `Xposition`, `Yposition`, `Zposition`, `Xrotation`,
//! `Yrotation`, `Zrotation`); an `End Site` holds only an `OFFSET`, the end of the joint's
//! bone. The `MOTION` section gives `Frames: n`, `Frame Time: seconds` and one line per frame
//! of every joint's channel values in the order the joints were read.
//!
//! A joint's pose in its parent is the translation by its offset plus its position channels,
//! then the rotations of its rotation channels applied in the order written: the joint's
//! orientation is `R = R1 · R2 · R3` of the elementary rotations (angles in the file's unit,
//! degrees by the format, times the caller's scale). [`Bvh::poses`] composes them down the
//! hierarchy into every joint's global position and orientation at a frame.

use std::fmt;

/// The deepest hierarchy read: deeper nesting is an error, so that the objects a model makes
/// of a file cannot exceed the depth its tree walks allow.
pub const MAX_DEPTH: usize = 200;

/// One channel of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// A translation along the axis (`0` x, `1` y, `2` z).
    Position(usize),
    /// A rotation about the axis (`0` x, `1` y, `2` z).
    Rotation(usize),
}

/// One joint of the hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name as written (`Hips`).
    pub name: String,
    /// Its parent's index in [`Bvh::joints`]; `None` for the root.
    pub parent: Option<usize>,
    /// Its origin in its parent's frame, in the file's units.
    pub offset: [f64; 3],
    /// Its channels, in the order of the motion's values.
    pub channels: Vec<Channel>,
    /// The index of its first channel in a frame's values.
    pub first_channel: usize,
    /// The offsets of its `End Site`s, in its frame.
    pub end_sites: Vec<[f64; 3]>,
}

/// A BVH file: its joints (parents before children, in file order) and its frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    /// The joints, the root first.
    pub joints: Vec<Joint>,
    /// The number of values of one frame.
    pub channel_count: usize,
    /// Seconds between frames.
    pub frame_time: f64,
    /// Every frame's values, frame after frame ([`Self::channel_count`] each).
    pub values: Vec<f64>,
}

/// A malformed file: the line (1-based) and what is wrong there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BvhError {
    /// The line of the file.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for BvhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for BvhError {}

/// One joint's global pose at a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Its origin.
    pub position: [f64; 3],
    /// Its orientation: the columns are its axes (rows of `[row][column]`).
    pub axes: [[f64; 3]; 3],
}

/// The words of a text with their line numbers.
struct Words<'t> {
    lines: std::iter::Enumerate<std::str::Lines<'t>>,
    current: Option<(usize, std::str::SplitWhitespace<'t>)>,
    line: usize,
}

impl<'t> Words<'t> {
    fn new(text: &'t str) -> Words<'t> {
        Words {
            lines: text.lines().enumerate(),
            current: None,
            line: 0,
        }
    }

    /// The next word and its line.
    fn next_word(&mut self) -> Option<(usize, &'t str)> {
        loop {
            if let Some((line, words)) = &mut self.current
                && let Some(word) = words.next()
            {
                self.line = *line;
                return Some((*line, word));
            }
            let (index, line) = self.lines.next()?;
            self.current = Some((index + 1, line.split_whitespace()));
        }
    }

    fn error(&self, message: impl Into<String>) -> BvhError {
        BvhError {
            line: self.line.max(1),
            message: message.into(),
        }
    }

    fn expect(&mut self, what: &str) -> Result<&'t str, BvhError> {
        self.next_word()
            .map(|(_, word)| word)
            .ok_or_else(|| self.error(format!("the file ends where {what} is expected")))
    }

    fn keyword(&mut self, keyword: &str) -> Result<(), BvhError> {
        let word = self.expect(&format!("`{keyword}`"))?;
        if word.eq_ignore_ascii_case(keyword) {
            Ok(())
        } else {
            Err(self.error(format!("`{keyword}` is expected, not `{word}`")))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let word = self.expect(what)?;
        match word.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.error(format!("{what} is expected, not `{word}`"))),
        }
    }

    fn vector(&mut self) -> Result<[f64; 3], BvhError> {
        Ok([
            self.number("an OFFSET's x")?,
            self.number("an OFFSET's y")?,
            self.number("an OFFSET's z")?,
        ])
    }
}

fn channel(word: &str) -> Option<Channel> {
    let lower = word.to_ascii_lowercase();
    let axis = match lower.as_bytes().first()? {
        b'x' => 0,
        b'y' => 1,
        b'z' => 2,
        _ => return None,
    };
    match &lower[1..] {
        "position" => Some(Channel::Position(axis)),
        "rotation" => Some(Channel::Rotation(axis)),
        _ => None,
    }
}

impl Bvh {
    /// Reads a BVH file's text.
    pub fn parse(text: &str) -> Result<Bvh, BvhError> {
        let mut words = Words::new(text);
        words.keyword("HIERARCHY")?;
        words.keyword("ROOT")?;
        let mut joints = Vec::new();
        let mut channel_count = 0;
        // The joints whose braces are open, innermost last; `None` for an End Site.
        let mut open: Vec<Option<usize>> = Vec::new();
        let name = words.expect("the root's name")?.to_owned();
        words.keyword("{")?;
        joints.push(Joint {
            name,
            parent: None,
            offset: [0.0; 3],
            channels: Vec::new(),
            first_channel: 0,
            end_sites: Vec::new(),
        });
        open.push(Some(0));
        while let Some(&innermost) = open.last() {
            let word = words.expect("`}`")?;
            match (word.to_ascii_uppercase().as_str(), innermost) {
                ("OFFSET", Some(joint)) => joints[joint].offset = words.vector()?,
                ("OFFSET", None) => {
                    let offset = words.vector()?;
                    if let Some(&Some(owner)) = open.iter().rev().nth(1) {
                        joints[owner].end_sites.push(offset);
                    }
                }
                ("CHANNELS", Some(joint)) => {
                    if !joints[joint].channels.is_empty() {
                        return Err(words.error(format!(
                            "joint `{}` has a second CHANNELS",
                            joints[joint].name
                        )));
                    }
                    let count = words.number("the number of channels")?;
                    if count.fract() != 0.0 || !(0.0..=6.0).contains(&count) {
                        return Err(
                            words.error(format!("a joint has 0 to 6 channels, not {count}"))
                        );
                    }
                    joints[joint].first_channel = channel_count;
                    for _ in 0..count as usize {
                        let name = words.expect("a channel's name")?;
                        let Some(kind) = channel(name) else {
                            return Err(words.error(format!(
                                "`{name}` is no channel (Xposition ... Zrotation)"
                            )));
                        };
                        joints[joint].channels.push(kind);
                    }
                    channel_count += count as usize;
                }
                ("JOINT", Some(parent)) => {
                    let name = words.expect("the joint's name")?.to_owned();
                    words.keyword("{")?;
                    if open.len() >= MAX_DEPTH {
                        return Err(
                            words.error(format!("the hierarchy is deeper than {MAX_DEPTH}"))
                        );
                    }
                    joints.push(Joint {
                        name,
                        parent: Some(parent),
                        offset: [0.0; 3],
                        channels: Vec::new(),
                        first_channel: channel_count,
                        end_sites: Vec::new(),
                    });
                    open.push(Some(joints.len() - 1));
                }
                ("END", Some(_)) => {
                    words.keyword("Site")?;
                    words.keyword("{")?;
                    open.push(None);
                }
                ("}", _) => {
                    open.pop();
                }
                (_, None) => {
                    return Err(
                        words.error(format!("an End Site holds only an OFFSET, not `{word}`"))
                    );
                }
                _ => {
                    return Err(words.error(format!(
                        "`{word}` where OFFSET, CHANNELS, JOINT, End Site or `}}` is expected"
                    )));
                }
            }
        }
        words.keyword("MOTION")?;
        words.keyword("Frames:")?;
        let frames = words.number("the number of frames")?;
        if frames.fract() != 0.0 || frames < 0.0 {
            return Err(words.error(format!("Frames: {frames} is no count")));
        }
        words.keyword("Frame")?;
        words.keyword("Time:")?;
        let frame_time = words.number("the frame time")?;
        if frame_time <= 0.0 {
            return Err(words.error(format!("Frame Time: {frame_time} is not positive")));
        }
        // The values are kept as they are read: the count the file states decides no allocation.
        let mut values = Vec::new();
        while let Some((_, word)) = words.next_word() {
            match word.parse::<f64>() {
                Ok(x) if x.is_finite() => values.push(x),
                _ => return Err(words.error(format!("a channel value is expected, not `{word}`"))),
            }
        }
        let expected = (frames as usize).checked_mul(channel_count);
        if expected != Some(values.len()) {
            return Err(words.error(format!(
                "{} values for {frames} frames of {channel_count} channels",
                values.len()
            )));
        }
        Ok(Bvh {
            joints,
            channel_count,
            frame_time,
            values,
        })
    }

    /// The number of frames.
    pub fn frame_count(&self) -> usize {
        self.values
            .len()
            .checked_div(self.channel_count)
            .unwrap_or(0)
    }

    /// One frame's values (empty past the last frame, or when the file has no channels).
    pub fn frame(&self, frame: usize) -> &[f64] {
        let start = frame.saturating_mul(self.channel_count);
        self.values
            .get(start..start.saturating_add(self.channel_count))
            .unwrap_or(&[])
    }

    /// Every joint's global pose at `frame` (the rest pose where the frame has no values):
    /// lengths times `translation_scale`, angles times `rotation_scale` (π/180 for the
    /// format's degrees).
    pub fn poses(&self, frame: usize, translation_scale: f64, rotation_scale: f64) -> Vec<Pose> {
        let values = self.frame(frame);
        let mut poses: Vec<Pose> = Vec::with_capacity(self.joints.len());
        for joint in &self.joints {
            let mut translation = joint.offset;
            let mut rotation = IDENTITY;
            for (k, channel) in joint.channels.iter().enumerate() {
                let value = values.get(joint.first_channel + k).copied().unwrap_or(0.0);
                match *channel {
                    Channel::Position(axis) => translation[axis] += value,
                    Channel::Rotation(axis) => {
                        rotation = product(&rotation, &elementary(axis, value * rotation_scale));
                    }
                }
            }
            let translation = translation.map(|x| x * translation_scale);
            let pose = match joint.parent.and_then(|parent| poses.get(parent)) {
                None => Pose {
                    position: translation,
                    axes: rotation,
                },
                Some(parent) => {
                    let moved = apply(&parent.axes, &translation);
                    Pose {
                        position: [0, 1, 2].map(|i| parent.position[i] + moved[i]),
                        axes: product(&parent.axes, &rotation),
                    }
                }
            };
            poses.push(pose);
        }
        poses
    }
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The rotation by `angle` radians about axis `axis` (0 x, 1 y, 2 z).
pub fn elementary(axis: usize, angle: f64) -> [[f64; 3]; 3] {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// The product `a · b` of two 3×3 matrices.
pub fn product(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// The product `a · v` of a 3×3 matrix and a vector.
pub fn apply(a: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hip with a thigh: the root moves and turns about y then x, the knee about z.
    const TWO_JOINTS: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT Knee
  {
    OFFSET 0 -40 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -30 10
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.01
0 90 0  0 0 0  0 0 0
10 90 5  90 90 0  90 0 0
";

    fn close(a: [f64; 3], b: [f64; 3]) {
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-12, "{a:?} against {b:?}");
        }
    }

    #[test]
    fn reads_the_hierarchy_and_the_frames() {
        let bvh = Bvh::parse(TWO_JOINTS).expect("a valid file");
        assert_eq!(bvh.joints.len(), 2);
        assert_eq!(bvh.joints[0].name, "Hips");
        assert_eq!(bvh.joints[1].parent, Some(0));
        assert_eq!(bvh.joints[1].offset, [0.0, -40.0, 0.0]);
        assert_eq!(bvh.joints[1].first_channel, 6);
        assert_eq!(bvh.joints[1].end_sites, vec![[0.0, -30.0, 10.0]]);
        assert_eq!(bvh.channel_count, 9);
        assert_eq!(bvh.frame_count(), 2);
        assert_eq!(bvh.frame_time, 0.01);
        assert_eq!(bvh.frame(1)[3], 90.0);
    }

    #[test]
    fn poses_follow_the_channels_in_their_order() {
        let bvh = Bvh::parse(TWO_JOINTS).expect("a valid file");
        let degrees = std::f64::consts::PI / 180.0;
        let rest = bvh.poses(0, 0.01, degrees);
        close(rest[0].position, [0.0, 0.9, 0.0]);
        close(rest[1].position, [0.0, 0.5, 0.0]);
        // Frame 1 by hand: the hips' R = Ry(90)·Rx(90), with
        // Ry(90) = [[0,0,1],[0,1,0],[-1,0,0]], Rx(90) = [[1,0,0],[0,0,-1],[0,1,0]],
        // so R = [[0,1,0],[0,0,-1],[-1,0,0]]. The knee's offset (0,-0.4,0) turns to
        // (-0.4, 0, 0): the knee at (0.1, 0.9, 0.05) + (-0.4, 0, 0).
        let moved = bvh.poses(1, 0.01, degrees);
        close(moved[0].position, [0.1, 0.9, 0.05]);
        close(moved[0].axes[0], [0.0, 1.0, 0.0]);
        close(moved[0].axes[1], [0.0, 0.0, -1.0]);
        close(moved[0].axes[2], [-1.0, 0.0, 0.0]);
        close(moved[1].position, [-0.3, 0.9, 0.05]);
        // The knee turns a further Rz(90) = [[0,-1,0],[1,0,0],[0,0,1]]: its axes are
        // R·Rz = [[1,0,0],[0,0,-1],[0,1,0]], so its end site (0,-0.3,0.1) is at
        // knee + (0, -0.1, -0.3).
        let end = apply(&moved[1].axes, &[0.0, -0.3, 0.1]);
        close(end, [0.0, -0.1, -0.3]);
    }

    #[test]
    fn malformed_files_name_their_line() {
        let cases = [
            ("", 1, "ends"),
            ("HIERARCHY\nROOT A\n{\n OFFSET 0 x 0\n}\n", 4, "y"),
            (
                "HIERARCHY\nROOT A\n{\n CHANNELS 2 Xposition Wrotation\n}\n",
                4,
                "Wrotation",
            ),
            ("HIERARCHY\nROOT A\n{\n CHANNELS 9\n}\n", 4, "0 to 6"),
            ("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n", 4, "ends"),
            (
                "HIERARCHY\nROOT A\n{\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1\n",
                9,
                "1 values for 2 frames",
            ),
            (
                "HIERARCHY\nROOT A\n{\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 1\nFrame Time: 0\n1\n",
                8,
                "not positive",
            ),
            (
                "HIERARCHY\nROOT A\n{\n CHANNELS 1 Xposition\n}\nMOTION\nFrames: 1\nFrame Time: 1\nnan\n",
                9,
                "channel value",
            ),
        ];
        for (text, line, words) in cases {
            let error = Bvh::parse(text).expect_err(text);
            assert_eq!(error.line, line, "{text:?}: {error}");
            assert!(error.message.contains(words), "{text:?}: {error}");
        }
    }

    #[test]
    fn a_hierarchy_too_deep_is_an_error() {
        let mut text = String::from("HIERARCHY\nROOT A\n{\n");
        for k in 0..MAX_DEPTH + 5 {
            text.push_str(&format!("JOINT J{k}\n{{\n"));
        }
        let error = Bvh::parse(&text).expect_err("too deep");
        assert!(error.message.contains("deeper"), "{error}");
    }

    #[test]
    fn any_prefix_of_a_file_is_an_error_or_a_file_never_a_panic() {
        for end in 0..TWO_JOINTS.len() {
            let _ = Bvh::parse(&TWO_JOINTS[..end]);
        }
    }
}
