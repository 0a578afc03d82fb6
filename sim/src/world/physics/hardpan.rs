//! The hardpan as rapier sees it: the terrain's hardpan as a height field over the area,
//! and the ray cast down against it that gives the wheels their floor ([`Underfoot`]).
//!
//! The field is parry's `HeightField` of the whole area, made lazily: its heights are made in
//! tiles around the wheels ([`NodeTiles`]), and a ray is cast against the two triangles of
//! the cell under it, built as `HeightField::triangles_at` builds them, with parry's
//! ray–triangle cast (written out in `DownTriangle`, what depends on the triangle alone made
//! once per cell, and pinned to parry's by a test). For a vertical ray that is all of
//! `HeightField`'s ray cast (its walk from cell to cell stops at the first), so the hits are
//! those of the whole-area height field, bit for bit, and set-up and memory do not grow with
//! the area. The cells the wheels are in keep their triangles ([`RecentCells`]).

use super::body::{from_rapier, to_rapier};
use crate::world::terrain::{NodeTiles, RecentCells, Terrain};
use nalgebra::Vector3;
use rapier3d::parry::query::{Ray, RayIntersection};
use rapier3d::parry::shape::{FeatureId, Triangle};
use rapier3d::prelude::*;

/// The hardpan of the terrain's area as a height field of `nrows × ncols` nodes: row `i`
/// runs along rapier z (field y from `y1` down to `y0`), column `j` along x; centred on the
/// area's centre, as `ColliderBuilder::heightfield(heights, scale).translation(centre)`
/// places it.
pub(super) struct HardpanField {
    nrows: usize,
    ncols: usize,
    /// The full extent `(x, 1, y)`, m.
    scale: Vector,
    /// Where the field's centre is (a translation only).
    pose: Pose,
    x0_m: f64,
    y1_m: f64,
    sx_m: f64,
    sy_m: f64,
    /// Heights by (column, row).
    nodes: NodeTiles<f32>,
    /// The triangles of the cells the wheels are in, by (row, column).
    recent: RecentCells<(DownTriangle, DownTriangle)>,
    /// A ray straight down in the field's frame, as `Ray::inverse_transform_by` turns it.
    down_local: Vector,
}

impl HardpanField {
    /// The hardpan of `terrain`'s area at its grid step; no height is made yet.
    pub fn new(terrain: &Terrain) -> Self {
        let spec = terrain.spec();
        let a = spec.area;
        let ncols = (((a.x1_m - a.x0_m) / spec.grid_m).round() as usize).max(1) + 1;
        let nrows = (((a.y1_m - a.y0_m) / spec.grid_m).round() as usize).max(1) + 1;
        let (sx_m, sy_m) = (a.x1_m - a.x0_m, a.y1_m - a.y0_m);
        let centre = Vector3::new(0.5 * (a.x0_m + a.x1_m), 0.5 * (a.y0_m + a.y1_m), 0.0);
        let mut pose = Pose::IDENTITY;
        pose.translation = to_rapier(&centre);
        HardpanField {
            nrows,
            ncols,
            scale: Vector::new(sx_m as f32, 1.0, sy_m as f32),
            pose,
            x0_m: a.x0_m,
            y1_m: a.y1_m,
            sx_m,
            sy_m,
            nodes: NodeTiles::new(ncols, nrows),
            recent: RecentCells::new(),
            down_local: Ray::new(Vector::ZERO, DOWN).inverse_transform_by(&pose).dir,
        }
    }

    /// Bytes its tiles hold now.
    pub fn tile_bytes(&self) -> usize {
        self.nodes.bytes()
    }

    /// The heights of the cell `(i, j)`'s corners `[(i, j), (i, j + 1), (i + 1, j),
    /// (i + 1, j + 1)]`, m.
    fn cell_heights(&self, terrain: &Terrain, i: usize, j: usize) -> [f32; 4] {
        self.nodes.corners(j, i, |js, is| {
            let xs: Vec<f64> = js
                .map(|j| self.x0_m + self.sx_m * j as f64 / (self.ncols - 1) as f64)
                .collect();
            let ys: Vec<f64> = is
                .map(|i| self.y1_m - self.sy_m * i as f64 / (self.nrows - 1) as f64)
                .collect();
            terrain
                .hardpan_heights_on_grid_m(&xs, &ys)
                .into_iter()
                .map(|h| h as f32)
                .collect()
        })
    }

    /// A ray straight down (`ray.dir = −Y`) against the field, as
    /// `shape.cast_ray_and_get_normal(pose, ray, max_toi, true)` casts it.
    fn cast_down(&self, terrain: &Terrain, ray: &Ray, max_toi: Real) -> Option<RayIntersection> {
        let local = ray.inverse_transform_by(&self.pose);
        let (o, half) = (local.origin, self.scale * 0.5);
        // The clip against the field's bounding box, across: a vertical ray misses the box
        // beside it; along, a miss of the box is a miss of its triangles.
        if o.x < -half.x || o.x > half.x || o.z < -half.z || o.z > half.z {
            return None;
        }
        let (i, j) = self.cell_at(o)?;
        let (tri1, tri2) = self.recent.get_or((i, j), || {
            let (t1, t2) = self.triangles_at(terrain, i, j);
            (
                DownTriangle::new(&t1, self.down_local),
                DownTriangle::new(&t2, self.down_local),
            )
        });
        let hit1 = tri1.cast(&local, max_toi);
        let hit2 = tri2.cast(&local, max_toi);
        let hit = match (hit1, hit2) {
            (Some(h1), Some(h2)) => Some(if h1.time_of_impact < h2.time_of_impact {
                h1
            } else {
                h2
            }),
            (h1, h2) => h1.or(h2),
        };
        hit.map(|h| h.transform_by(&self.pose))
    }

    /// The cell under a local point, as `HeightField::cell_at_point` finds it (and the
    /// corner cell its ray cast falls back to, whose triangles do not exist: `None`).
    fn cell_at(&self, p: Vector) -> Option<(usize, usize)> {
        let scaled = p / self.scale;
        if scaled.x < -0.5 || scaled.x > 0.5 || scaled.z < -0.5 || scaled.z > 0.5 {
            return None;
        }
        let quantize = |v: Real, cell: Real, n: usize| {
            ((v + 0.5) / cell).floor().clamp(0.0, (n - 1) as Real) as usize
        };
        let j = quantize(scaled.x, self.unit_cell_width(), self.ncols);
        let i = quantize(scaled.z, self.unit_cell_height(), self.nrows);
        (i < self.nrows - 1 && j < self.ncols - 1).then_some((i, j))
    }

    fn unit_cell_width(&self) -> Real {
        1.0 / (self.ncols as Real - 1.0)
    }

    fn unit_cell_height(&self) -> Real {
        1.0 / (self.nrows as Real - 1.0)
    }

    /// The cell's two triangles, as `HeightField::triangles_at` makes them (no zigzag).
    fn triangles_at(&self, terrain: &Terrain, i: usize, j: usize) -> (Triangle, Triangle) {
        let (cell_width, cell_height) = (self.unit_cell_width(), self.unit_cell_height());
        let z0 = -0.5 + cell_height * (i as Real);
        let z1 = -0.5 + cell_height * ((i + 1) as Real);
        let x0 = -0.5 + cell_width * (j as Real);
        let x1 = -0.5 + cell_width * ((j + 1) as Real);
        let [y00, y01, y10, y11] = self.cell_heights(terrain, i, j);
        let p00 = Vector::new(x0, y00, z0) * self.scale;
        let p10 = Vector::new(x0, y10, z1) * self.scale;
        let p01 = Vector::new(x1, y01, z0) * self.scale;
        let p11 = Vector::new(x1, y11, z1) * self.scale;
        (Triangle::new(p00, p10, p01), Triangle::new(p10, p11, p01))
    }
}

/// The direction of the wheels' rays, rapier axes: straight down.
const DOWN: Vector = Vector::new(0.0, -1.0, 0.0);

/// A cell's triangle made ready for rays straight down: parry's ray–triangle cast
/// (`Triangle::cast_local_ray_and_get_normal`, its `local_ray_intersection_with_triangle`)
/// written out with what depends on the triangle and the ray's direction alone (the edges,
/// the normal, its component along the ray, its unit vector and the inverse) computed once per
/// cell instead of once per ray; the rest with parry's operations in its order. The test at
/// the end casts both ways and compares every bit; it is what fails if a parry upgrade changes
/// its cast.
#[derive(Debug, Clone, Copy)]
struct DownTriangle {
    a: Vector,
    ab: Vector,
    ac: Vector,
    /// `ab × ac`.
    n: Vector,
    /// `n · dir`, signed.
    d: Real,
    /// `1 / |d|`.
    inv_d: Real,
    /// `n` normalised (`n` itself where `d = 0`, which no ray hits).
    unit_n: Vector,
}

impl DownTriangle {
    /// `tri` for rays along `dir`.
    fn new(tri: &Triangle, dir: Vector) -> Self {
        let (ab, ac) = (tri.b - tri.a, tri.c - tri.a);
        let n = ab.cross(ac);
        let d = n.dot(dir);
        DownTriangle {
            a: tri.a,
            ab,
            ac,
            n,
            d,
            inv_d: 1.0 / d.abs(),
            unit_n: if d == 0.0 { n } else { n.normalize() },
        }
    }

    /// The hit of `ray` (along the direction this was made for) within `max_toi`, as
    /// `Triangle::cast_local_ray_and_get_normal(ray, max_toi, true)` gives it.
    fn cast(&self, ray: &Ray, max_toi: Real) -> Option<RayIntersection> {
        if self.d == 0.0 {
            return None;
        }
        let ap = ray.origin - self.a;
        let t = ap.dot(self.n);
        if (t < 0.0 && self.d < 0.0) || (t > 0.0 && self.d > 0.0) {
            return None;
        }
        let fid = if self.d < 0.0 { 0 } else { 1 };
        let d = self.d.abs();
        let e = -ray.dir.cross(ap);
        let (time_of_impact, normal) = if t < 0.0 {
            let v = -self.ac.dot(e);
            if v < 0.0 || v > d {
                return None;
            }
            let w = self.ab.dot(e);
            if w < 0.0 || v + w > d {
                return None;
            }
            (-t * self.inv_d, -self.unit_n)
        } else {
            let v = self.ac.dot(e);
            if v < 0.0 || v > d {
                return None;
            }
            let w = -self.ab.dot(e);
            if w < 0.0 || v + w > d {
                return None;
            }
            (t * self.inv_d, self.unit_n)
        };
        (time_of_impact <= max_toi)
            .then(|| RayIntersection::new(time_of_impact, normal, FeatureId::Face(fid)))
    }
}

/// What lies under the machine in one step: the terrain's queries and the hardpan's height
/// field.
pub(super) struct Underfoot<'a> {
    /// The terrain.
    pub terrain: &'a Terrain,
    /// The hardpan's height field.
    pub hardpan: &'a HardpanField,
}

impl Underfoot<'_> {
    /// The hardpan under a point: height and unit normal, by a ray cast against the height
    /// field; the terrain's analytic height where the ray misses (off the area, or exactly
    /// on a grid line).
    pub fn hardpan_below(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let top = 2.0;
        let ray = Ray::new(to_rapier(&(p + Vector3::new(0.0, 0.0, top))), DOWN);
        if let Some(hit) = self
            .hardpan
            .cast_down(self.terrain, &ray, 2.0 * top as f32 + 2.0)
        {
            let n = from_rapier(hit.normal);
            if n.z > 0.05 {
                return (p.z + top - f64::from(hit.time_of_impact), n.normalize());
            }
        }
        (self.terrain.hardpan_height_m(p.x, p.y), Vector3::z())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::parry::query::RayCast;

    /// The bits of a hit: its time, its normal and its face.
    fn bits(h: Option<RayIntersection>) -> Option<(u32, [u32; 3], FeatureId)> {
        h.map(|h| {
            let n = h.normal;
            (
                h.time_of_impact.to_bits(),
                [n.x.to_bits(), n.y.to_bits(), n.z.to_bits()],
                h.feature,
            )
        })
    }

    #[test]
    fn the_prepared_cast_is_parrys_bit_for_bit() {
        // A fixed stream of numbers in [-1, 1) (an LCG: no seed to manage).
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 40) as f32 / (1u64 << 23) as f32 - 1.0
        };
        let mut hits = 0;
        for _ in 0..2_000 {
            // Triangles like a cell's (both windings: the second flips the normal down), and
            // ones tilted anyhow.
            let (x0, z0, w) = (next() * 100.0, next() * 100.0, 0.25 + 0.2 * next());
            let h = [next(), next(), next()].map(|v| 0.3 * v);
            let cell = Triangle::new(
                Vector::new(x0, h[0], z0),
                Vector::new(x0, h[1], z0 + w),
                Vector::new(x0 + w, h[2], z0),
            );
            let flipped = Triangle::new(cell.a, cell.c, cell.b);
            let tilted = Triangle::new(
                Vector::new(x0, h[0], z0),
                Vector::new(x0 + w * next(), 2.0 * h[1], z0 + w),
                Vector::new(x0 + w, h[2], z0 + w * next()),
            );
            for tri in [cell, flipped, tilted] {
                let prepared = DownTriangle::new(&tri, DOWN);
                // Inside, on the edges and corners (the diagonal shared with the next
                // triangle), outside, from above and from below.
                for (u, v) in [(0.3, 0.3), (0.0, 0.5), (0.5, 0.5), (1.0, 0.0), (0.0, 0.0)]
                    .into_iter()
                    .chain((0..6).map(|_| (0.5 + 0.7 * next(), 0.5 + 0.7 * next())))
                {
                    for y in [2.0, 0.05, -2.0] {
                        let o = tri.a + (tri.b - tri.a) * u + (tri.c - tri.a) * v;
                        let ray = Ray::new(Vector::new(o.x, y, o.z), DOWN);
                        let theirs = tri.cast_local_ray_and_get_normal(&ray, 6.0, true);
                        hits += usize::from(theirs.is_some());
                        assert_eq!(
                            bits(prepared.cast(&ray, 6.0)),
                            bits(theirs),
                            "{tri:?} {ray:?}"
                        );
                        assert_eq!(
                            bits(prepared.cast(&ray, 0.5)),
                            bits(tri.cast_local_ray_and_get_normal(&ray, 0.5, true)),
                            "{tri:?} {ray:?} within 0.5"
                        );
                    }
                }
            }
        }
        assert!(hits > 20_000, "{hits} hits: the cases reach the triangles");
    }
}
