//! `AnyForceSurfaceContact`: the force between two STL surfaces that penetrate each other.
//!
//! The reference records only what the tutorial says: the force follows "a linear law between
//! penetration volume and force" with the `PressureModule` as constant, it acts at the centre
//! of pressure, and it is zero when the volumes do not penetrate; the FDK appendix adds that
//! the distances are computed for each vertex of the master surface to the slave surface, and
//! that the master's vertex normals give the force's direction. The law here fills in the
//! rest as an elastic foundation (**I**):
//! - each vertex of the master that lies behind the slave surface (inside it) at a depth `d`
//!   (its distance to the slave's nearest point), with `a` its share of the master's area (a
//!   third of its triangles'), adds a volume `w = d a` and a pressure force
//!   `PressureModule · w` along its own outward normal, pushing the slave away;
//! - the contact force is the sum of these, acting on the slave at the centre of pressure
//!   (the vertices' mean weighted by `w`); the master takes the opposite force at the same
//!   point; the penetration volume is `Σ w`;
//! - only surfaces that face each other touch: `w` is scaled by how squarely the vertex's
//!   normal opposes the slave's (`−n_m · n_s`, 0 for the back of a thin plate) and by how
//!   squarely the vertex lies behind the slave's nearest point (`(q − x)·n_s / |q − x|`, which
//!   falls to 0 beyond the open rim of a surface, where the way out is sideways).
//!
//! So depth, weight and direction move continuously with the positions, except where the
//! nearest point jumps from one part of the slave to another (sharp edges, the appendix's
//! warning), which the force-dependent iteration has to live with.
//!
//! The slave's triangles are held in a bounding-volume hierarchy in its own frame, so a
//! contact costs one nearest-point query per master vertex inside the slave's bounding box.

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use anyscript_formats::stl::Mesh;

/// An STL surface placed on a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSurface {
    /// The surface (absolute name).
    pub name: String,
    /// The frame that holds it.
    pub frame: usize,
    /// Its vertices and triangles in the frame's coordinates (`ScaleXYZ` applied).
    pub mesh: Arc<Mesh>,
}

/// The geometry of one contact pair, prepared at load time.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// The master surface (listed first).
    pub master: ContactSurface,
    /// The slave surface.
    pub slave: ContactSurface,
    /// Force per penetration volume (N/m³).
    pub module: f64,
    /// The slave's triangles, for the nearest point to each master vertex.
    tree: Arc<Tree>,
    /// The master's vertex areas and unit normals, in its frame.
    master_areas: Arc<Vec<f64>>,
    master_normals: Arc<Vec<Vector3<f64>>>,
}

/// The force of a contact at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactForce {
    /// The force on the slave (global); the master takes its opposite.
    pub force: Vector3<f64>,
    /// Where it acts (global): the centre of pressure (the slave's frame origin when there
    /// is no contact).
    pub point: Vector3<f64>,
    /// The penetration volume.
    pub volume: f64,
}

impl Contact {
    /// Prepares a contact between `master` and `slave`.
    pub fn new(master: ContactSurface, slave: ContactSurface, module: f64) -> Contact {
        let tree = Arc::new(Tree::build(&slave.mesh));
        let (areas, normals) = vertex_areas_and_normals(&master.mesh);
        Contact {
            master,
            slave,
            module,
            tree,
            master_areas: Arc::new(areas),
            master_normals: Arc::new(normals),
        }
    }

    /// The frames the contact force acts on, each with the sign it takes the force with: the
    /// slave is pushed out (+), the master back (−), both at the centre of pressure.
    pub fn sides(&self) -> [(usize, f64); 2] {
        [(self.slave.frame, 1.0), (self.master.frame, -1.0)]
    }

    /// The contact force with the master's and the slave's frames at these poses (global
    /// axes and origin).
    pub fn force(
        &self,
        (master_axes, master_origin): (Matrix3<f64>, Vector3<f64>),
        (slave_axes, slave_origin): (Matrix3<f64>, Vector3<f64>),
    ) -> ContactForce {
        // Master vertices and normals in the slave's frame: x = Sᵀ (M v + m − s).
        let to_slave = slave_axes.transpose() * master_axes;
        let shift = slave_axes.transpose() * (master_origin - slave_origin);
        let mut force = Vector3::zeros();
        let mut weighted_points = Vector3::zeros();
        let mut volume = 0.0;
        for (k, vertex) in self.master.mesh.vertices.iter().enumerate() {
            let x = to_slave * vertex + shift;
            if !self.tree.bounds.contains(&x) {
                continue;
            }
            let Some(hit) = self.tree.nearest(&self.slave.mesh, &x) else {
                continue;
            };
            // Inside: behind the nearest triangle. How squarely it lies behind it fades the
            // vertex out towards the open rim (beyond the edge the way out is sideways) and
            // how squarely the surfaces face each other fades out the back of a thin plate:
            // both continuously, so the force has no jumps there.
            let out = hit.point - x;
            let depth = out.norm();
            let behind = out.dot(&hit.normal);
            if behind <= 0.0 || depth == 0.0 {
                continue;
            }
            let normal = to_slave * self.master_normals[k];
            let facing = -normal.dot(&hit.normal);
            if facing <= 0.0 {
                continue;
            }
            let w = depth * self.master_areas[k] * (behind / depth) * facing;
            volume += w;
            force += normal * (self.module * w);
            weighted_points += x * w;
        }
        if volume <= 0.0 {
            return ContactForce {
                force: Vector3::zeros(),
                point: slave_origin,
                volume: 0.0,
            };
        }
        ContactForce {
            force: slave_axes * force,
            point: slave_axes * (weighted_points / volume) + slave_origin,
            volume,
        }
    }
}

/// Per vertex: a third of the area of its triangles, and the area-weighted normal.
fn vertex_areas_and_normals(mesh: &Mesh) -> (Vec<f64>, Vec<Vector3<f64>>) {
    let mut areas = vec![0.0; mesh.vertices.len()];
    let mut normals = vec![Vector3::zeros(); mesh.vertices.len()];
    for (k, triangle) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = mesh.corners(k);
        let cross = (b - a).cross(&(c - a));
        let area = 0.5 * cross.norm();
        for &i in triangle {
            areas[i as usize] += area / 3.0;
            normals[i as usize] += cross;
        }
    }
    for normal in &mut normals {
        *normal = normal.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
    }
    (areas, normals)
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Aabb {
    min: Vector3<f64>,
    max: Vector3<f64>,
}

impl Aabb {
    fn empty() -> Aabb {
        Aabb {
            min: Vector3::repeat(f64::INFINITY),
            max: Vector3::repeat(f64::NEG_INFINITY),
        }
    }

    fn grow(&mut self, p: &Vector3<f64>) {
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }

    fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    fn distance_squared(&self, p: &Vector3<f64>) -> f64 {
        (0..3)
            .map(|i| {
                let d = (self.min[i] - p[i]).max(p[i] - self.max[i]).max(0.0);
                d * d
            })
            .sum()
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Leaf { bounds: Aabb, triangles: Vec<u32> },
    Split { bounds: Aabb, children: [usize; 2] },
}

impl Node {
    fn bounds(&self) -> &Aabb {
        match self {
            Node::Leaf { bounds, .. } | Node::Split { bounds, .. } => bounds,
        }
    }
}

/// A bounding-volume hierarchy over a mesh's triangles (median splits, leaves of ≤ 4).
#[derive(Debug, Clone, PartialEq)]
struct Tree {
    nodes: Vec<Node>,
    normals: Vec<Vector3<f64>>,
    bounds: Aabb,
}

/// The nearest point of a mesh to a query point.
struct Hit {
    point: Vector3<f64>,
    /// The outward normal of its triangle.
    normal: Vector3<f64>,
}

impl Tree {
    fn build(mesh: &Mesh) -> Tree {
        let normals = (0..mesh.triangles.len())
            .map(|k| {
                let [a, b, c] = mesh.corners(k);
                (b - a)
                    .cross(&(c - a))
                    .try_normalize(0.0)
                    .unwrap_or_else(Vector3::zeros)
            })
            .collect();
        let centres: Vec<Vector3<f64>> = (0..mesh.triangles.len())
            .map(|k| {
                let [a, b, c] = mesh.corners(k);
                (a + b + c) / 3.0
            })
            .collect();
        let mut tree = Tree {
            nodes: Vec::new(),
            normals,
            bounds: Aabb::empty(),
        };
        let all: Vec<u32> = (0..mesh.triangles.len() as u32).collect();
        tree.split(mesh, &centres, all);
        // Grown by a tenth of its diagonal on every side: a vertex just behind a flat or thin
        // surface is outside its box but inside the surface.
        let mut bounds = *tree.nodes[0].bounds();
        let margin = 0.1 * (bounds.max - bounds.min).norm();
        bounds.min -= Vector3::repeat(margin);
        bounds.max += Vector3::repeat(margin);
        tree.bounds = bounds;
        tree
    }

    fn split(&mut self, mesh: &Mesh, centres: &[Vector3<f64>], mut triangles: Vec<u32>) -> usize {
        let mut bounds = Aabb::empty();
        for &k in &triangles {
            for corner in mesh.corners(k as usize) {
                bounds.grow(&corner);
            }
        }
        let index = self.nodes.len();
        if triangles.len() <= 4 {
            self.nodes.push(Node::Leaf { bounds, triangles });
            return index;
        }
        let extent = bounds.max - bounds.min;
        let axis = extent.imax();
        triangles.sort_by(|&a, &b| centres[a as usize][axis].total_cmp(&centres[b as usize][axis]));
        let upper = triangles.split_off(triangles.len() / 2);
        self.nodes.push(Node::Split {
            bounds,
            children: [0, 0],
        });
        let left = self.split(mesh, centres, triangles);
        let right = self.split(mesh, centres, upper);
        self.nodes[index] = Node::Split {
            bounds,
            children: [left, right],
        };
        index
    }

    fn nearest(&self, mesh: &Mesh, x: &Vector3<f64>) -> Option<Hit> {
        let mut best: Option<(f64, Hit)> = None;
        let mut stack = vec![0usize];
        while let Some(node) = stack.pop() {
            let limit = best.as_ref().map_or(f64::INFINITY, |(d, _)| *d);
            if self.nodes[node].bounds().distance_squared(x) > limit {
                continue;
            }
            match &self.nodes[node] {
                Node::Leaf { triangles, .. } => {
                    for &k in triangles {
                        let [a, b, c] = mesh.corners(k as usize);
                        let point = closest_on_triangle(x, &a, &b, &c);
                        let d = (point - x).norm_squared();
                        if best.as_ref().is_none_or(|(best, _)| d < *best) {
                            best = Some((
                                d,
                                Hit {
                                    point,
                                    normal: self.normals[k as usize],
                                },
                            ));
                        }
                    }
                }
                Node::Split { children, .. } => {
                    // The nearer child last, so it is searched first.
                    let [l, r] = *children;
                    let dl = self.nodes[l].bounds().distance_squared(x);
                    let dr = self.nodes[r].bounds().distance_squared(x);
                    if dl < dr {
                        stack.extend([r, l]);
                    } else {
                        stack.extend([l, r]);
                    }
                }
            }
        }
        best.map(|(_, hit)| hit)
    }
}

/// The point of triangle `abc` nearest to `p` (Ericson, Real-Time Collision Detection,
/// 5.1.5).
fn closest_on_triangle(
    p: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Vector3<f64> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (c - b) * w;
    }
    let denominator = va + vb + vc;
    if denominator.abs() < f64::MIN_POSITIVE {
        return *a;
    }
    let v = vb / denominator;
    let w = vc / denominator;
    a + ab * v + ac * w
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square grid of `n × n` cells of side `size`, in the plane z = `z`, its normal +z
    /// (`up`) or −z.
    pub(crate) fn plate(n: usize, size: f64, z: f64, up: bool) -> Mesh {
        let mut mesh = Mesh::default();
        let step = size / n as f64;
        for i in 0..=n {
            for j in 0..=n {
                mesh.vertices.push(Vector3::new(
                    -size / 2.0 + step * i as f64,
                    -size / 2.0 + step * j as f64,
                    z,
                ));
            }
        }
        let at = |i: usize, j: usize| (i * (n + 1) + j) as u32;
        for i in 0..n {
            for j in 0..n {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                if up {
                    mesh.triangles.push([a, b, c]);
                    mesh.triangles.push([a, c, d]);
                } else {
                    mesh.triangles.push([a, c, b]);
                    mesh.triangles.push([a, d, c]);
                }
            }
        }
        mesh
    }

    #[test]
    fn the_nearest_point_is_found_as_by_brute_force() {
        let mesh = plate(7, 1.0, 0.0, true);
        let tree = Tree::build(&mesh);
        for x in [
            Vector3::new(0.13, -0.21, 0.3),
            Vector3::new(0.7, 0.1, -0.2),
            Vector3::new(-0.49, 0.49, -0.01),
        ] {
            let hit = tree.nearest(&mesh, &x).expect("a point");
            let brute = (0..mesh.triangles.len())
                .map(|k| {
                    let [a, b, c] = mesh.corners(k);
                    (closest_on_triangle(&x, &a, &b, &c) - x).norm()
                })
                .fold(f64::INFINITY, f64::min);
            assert!(((hit.point - x).norm() - brute).abs() < 1e-12);
        }
        let inside = tree
            .nearest(&mesh, &Vector3::new(0.13, -0.21, -0.05))
            .expect("a point");
        assert!((inside.point.z).abs() < 1e-12);
        assert!((inside.normal - Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn vertex_areas_add_up_to_the_surface() {
        let (areas, normals) = vertex_areas_and_normals(&plate(5, 2.0, 0.0, false));
        assert!((areas.iter().sum::<f64>() - 4.0).abs() < 1e-12);
        assert!(normals.iter().all(|n| (n + Vector3::z()).norm() < 1e-12));
    }
}
