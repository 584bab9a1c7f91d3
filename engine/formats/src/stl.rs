//! STL surface files (`AnySurfSTL.FileName`): ASCII (`solid ... facet normal ... vertex x y z
//! ... endsolid`) and binary (80-byte header, triangle count, 50 bytes per triangle), read into
//! an indexed triangle mesh. Vertices that are bitwise equal are merged, so that each vertex
//! knows its triangles (its share of the area, the mesh's open edges).
//!
//! Every count and offset is checked against the data: a truncated or malformed file is an
//! error that says where, never a panic.

use nalgebra::Vector3;
use rustc_hash::FxHashMap;

/// An indexed triangle mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// The distinct vertices.
    pub vertices: Vec<Vector3<f64>>,
    /// The triangles, counter-clockwise seen from outside (their normals point out).
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Parses an STL file, ASCII or binary.
    pub fn parse(bytes: &[u8]) -> Result<Mesh, String> {
        let triangles = if looks_ascii(bytes) {
            parse_ascii(bytes)?
        } else {
            parse_binary(bytes)?
        };
        if triangles.is_empty() {
            return Err("the file holds no triangles".to_owned());
        }
        let mut mesh = Mesh::default();
        let mut index: FxHashMap<[u64; 3], u32> = FxHashMap::default();
        for corners in triangles {
            let mut ids = [0u32; 3];
            for (slot, corner) in ids.iter_mut().zip(corners) {
                if !corner.iter().all(|c| c.is_finite()) {
                    return Err("a vertex is not a finite number".to_owned());
                }
                let key = [corner.x.to_bits(), corner.y.to_bits(), corner.z.to_bits()];
                let next = mesh.vertices.len() as u32;
                *slot = *index.entry(key).or_insert_with(|| {
                    mesh.vertices.push(corner);
                    next
                });
            }
            // Degenerate triangles (two corners the same) carry no area and no normal.
            if ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2] {
                mesh.triangles.push(ids);
            }
        }
        Ok(mesh)
    }

    /// The corners of triangle `k`.
    pub fn corners(&self, k: usize) -> [Vector3<f64>; 3] {
        self.triangles[k].map(|i| self.vertices[i as usize])
    }

    /// The mesh as a binary STL file (single precision, normals left zero as readers
    /// recompute them from the corners), for fixtures; `header` goes in the 80-byte header.
    pub fn to_binary(&self, header: &str) -> Vec<u8> {
        let mut bytes: Vec<u8> = header.bytes().take(80).collect();
        bytes.resize(80, b' ');
        bytes.extend((self.triangles.len() as u32).to_le_bytes());
        for k in 0..self.triangles.len() {
            bytes.extend([0u8; 12]);
            for corner in self.corners(k) {
                for c in corner.iter() {
                    bytes.extend((*c as f32).to_le_bytes());
                }
            }
            bytes.extend([0u8; 2]);
        }
        bytes
    }
}

/// A binary file may also start with `solid`: it is ASCII only when its size is not the one
/// its triangle count gives and it holds the `facet` keyword.
fn looks_ascii(bytes: &[u8]) -> bool {
    if !bytes.trim_ascii_start().starts_with(b"solid") {
        return false;
    }
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|n| n.checked_add(84)) == Some(bytes.len()) {
            return false;
        }
    }
    bytes.windows(5).any(|w| w == b"facet")
}

fn parse_ascii(bytes: &[u8]) -> Result<Vec<[Vector3<f64>; 3]>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut triangles = Vec::new();
    let mut corners: Vec<Vector3<f64>> = Vec::with_capacity(3);
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vertex") => {
                let mut xyz = [0.0; 3];
                for c in &mut xyz {
                    let word = words.next().ok_or_else(|| {
                        format!("line {}: a vertex needs three numbers", number + 1)
                    })?;
                    *c = word
                        .parse()
                        .map_err(|_| format!("line {}: '{word}' is not a number", number + 1))?;
                }
                if corners.len() == 3 {
                    return Err(format!(
                        "line {}: a facet has more than three vertices",
                        number + 1
                    ));
                }
                corners.push(Vector3::from(xyz));
            }
            Some("endfacet") => {
                let [a, b, c] = corners[..] else {
                    return Err(format!(
                        "line {}: a facet has {} vertices, not three",
                        number + 1,
                        corners.len()
                    ));
                };
                triangles.push([a, b, c]);
                corners.clear();
            }
            _ => {}
        }
    }
    Ok(triangles)
}

fn parse_binary(bytes: &[u8]) -> Result<Vec<[Vector3<f64>; 3]>, String> {
    let Some(count) = bytes.get(80..84) else {
        return Err(format!(
            "{} bytes: too short for a binary STL header (84 bytes)",
            bytes.len()
        ));
    };
    let count = u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as usize;
    let needed = count
        .checked_mul(50)
        .and_then(|n| n.checked_add(84))
        .ok_or("the triangle count is too large")?;
    if bytes.len() < needed {
        return Err(format!(
            "the header counts {count} triangles ({needed} bytes) but the file has {} bytes",
            bytes.len()
        ));
    }
    let float = |at: usize| {
        f64::from(f32::from_le_bytes([
            bytes[at],
            bytes[at + 1],
            bytes[at + 2],
            bytes[at + 3],
        ]))
    };
    let mut triangles = Vec::with_capacity(count);
    for k in 0..count {
        // 12 bytes of normal, then three corners, then 2 bytes of attributes.
        let base = 84 + 50 * k + 12;
        let corner = |c: usize| {
            let at = base + 12 * c;
            Vector3::new(float(at), float(at + 4), float(at + 8))
        };
        triangles.push([corner(0), corner(1), corner(2)]);
    }
    Ok(triangles)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: &str = "solid square\n\
        facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 1 1 0\n endloop\nendfacet\n\
        facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 1 0\n  vertex 0 1 0\n endloop\nendfacet\n\
        endsolid square\n";

    #[test]
    fn ascii_and_binary_files_give_the_same_mesh() {
        let ascii = Mesh::parse(SQUARE.as_bytes()).expect("ascii");
        assert_eq!(ascii.vertices.len(), 4);
        assert_eq!(ascii.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        // A binary file may start with `solid` too.
        let bytes = ascii.to_binary("solid but binary");
        assert_eq!(Mesh::parse(&bytes).expect("binary"), ascii);
    }

    #[test]
    fn broken_files_are_errors_not_panics() {
        let bytes = Mesh::parse(SQUARE.as_bytes())
            .expect("ascii")
            .to_binary("square");
        for end in 0..bytes.len() {
            let _ = Mesh::parse(&bytes[..end]);
        }
        assert!(Mesh::parse(&bytes[..100]).is_err());
        let four = SQUARE.replacen("  vertex 1 1 0\n", "  vertex 1 1 0\n  vertex 2 2 0\n", 1);
        assert!(
            Mesh::parse(four.as_bytes())
                .expect_err("four vertices")
                .contains("more than three")
        );
        let word = SQUARE.replacen("vertex 1 0 0", "vertex 1 x 0", 1);
        assert!(
            Mesh::parse(word.as_bytes())
                .expect_err("not a number")
                .contains("'x'")
        );
        assert!(Mesh::parse(b"solid empty\nendsolid\n").is_err());
        for end in 0..SQUARE.len() {
            let _ = Mesh::parse(&SQUARE.as_bytes()[..end]);
        }
    }
}
