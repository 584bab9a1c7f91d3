//! A square plate as a binary STL file, for the contact fixtures of the tests and benchmarks.

use anyscript_formats::stl::Mesh;
use nalgebra::Vector3;

/// A square plate of `n × n` cells of side `size` in the x-z plane at height 0, its normal
/// +y (`up`) or −y, as a binary STL file.
pub fn plate(n: usize, size: f64, up: bool) -> Vec<u8> {
    let step = size / n as f64;
    let mut mesh = Mesh::default();
    for i in 0..=n {
        for j in 0..=n {
            mesh.vertices.push(Vector3::new(
                -size / 2.0 + step * i as f64,
                0.0,
                -size / 2.0 + step * j as f64,
            ));
        }
    }
    let at = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            // (b − a) × (c − a) points down (x × z = −y).
            if up {
                mesh.triangles.extend([[a, c, b], [a, d, c]]);
            } else {
                mesh.triangles.extend([[a, b, c], [a, c, d]]);
            }
        }
    }
    mesh.to_binary("plate written for the engine's contact fixtures")
}
