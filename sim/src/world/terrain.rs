//! The terrain as a query interface: soil-surface and hardpan heights, their gradients, and
//! the ground at a point. Built once from a [`TerrainSpec`]; the hardpan is also sampled
//! into the rapier height field the wheels' rays are cast against (see `physics`).
//!
//! The physics' force elements see a terrain only through [`TerrainQuery`] (after Chrono's
//! `ChTerrain`: height, normal and soil at a point), so how a terrain holds its field (one
//! grid over the whole area, as [`Terrain`] does, or tiles made as they are needed) is the
//! terrain's own affair.

use crate::world::rng;
use nalgebra::Vector3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use scenarios::terrain::{RandomField, Rect, RoughnessSpectrum, Slope, TerrainSpec};
use vehicle_model::soil::Ground;

/// One plane wave of the hardpan roughness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Wave {
    kx_per_m: f64,
    ky_per_m: f64,
    phase_rad: f64,
    amplitude_m: f64,
}

/// The terrain, ready to be queried.
///
/// Building it costs the same for any area: the fields a grid samples (the soft layer's
/// strength here, the hardpan in `physics`) are made in tiles (`NodeTiles`) where they are
/// asked for, and each node takes the value the whole grid's build gave it.
#[derive(Debug, Clone)]
pub struct Terrain {
    spec: TerrainSpec,
    waves: Vec<Wave>,
    depth_waves: Vec<Wave>,
    strength: Option<StrengthField>,
}

/// Two terrains are equal when they were built alike; their tiles are a cache.
impl PartialEq for Terrain {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec
            && self.waves == other.waves
            && self.depth_waves == other.depth_waves
            && self.strength.as_ref().map(|s| &s.waves) == other.strength.as_ref().map(|s| &s.waves)
    }
}

/// Nodes along a tile's side, less one: a tile holds `TILE_CELLS + 1` nodes a side, so the
/// four corners of each of its cells are in it.
const TILE_CELLS: usize = 64;

/// Tiles kept at once (the least recently used one makes room): enough for the three wheels
/// and the floats near a tile's corner, and for a U-turn's both rows.
const MAX_TILES: usize = 16;

/// One tile: the nodes `a0..a0 + na` × `b0..b0 + nb` of a grid, row-major (`b` outer).
#[derive(Debug, Clone)]
struct Tile<T> {
    a0: usize,
    b0: usize,
    na: usize,
    values: Vec<T>,
}

/// A field sampled on the nodes of a grid of `nx × ny` nodes, made a tile at a time where it
/// is read and kept for the last [`MAX_TILES`] tiles: memory and set-up do not grow with the
/// area. A node's value depends only on its indices (the `fill` passed in computes nodes
/// from their coordinates alone), so a tile made twice is the same, and the values are
/// those of the whole grid made at once.
#[derive(Debug)]
pub(crate) struct NodeTiles<T> {
    nx: usize,
    ny: usize,
    tiles: std::cell::RefCell<Vec<Tile<T>>>,
}

/// A copy starts with no tiles: they are a cache.
impl<T: Copy> Clone for NodeTiles<T> {
    fn clone(&self) -> Self {
        NodeTiles::new(self.nx, self.ny)
    }
}

impl<T: Copy> NodeTiles<T> {
    /// A grid of `nx × ny` nodes (each at least 2), no tile made yet.
    pub(crate) fn new(nx: usize, ny: usize) -> Self {
        NodeTiles {
            nx,
            ny,
            tiles: std::cell::RefCell::new(Vec::new()),
        }
    }

    /// The four corners of the cell `(a, b)`, `a < nx − 1`, `b < ny − 1`:
    /// `[(a, b), (a + 1, b), (a, b + 1), (a + 1, b + 1)]`. `fill(as, bs)` makes a tile: the
    /// values of the nodes `as × bs`, row-major with `bs` outer.
    pub(crate) fn corners(
        &self,
        a: usize,
        b: usize,
        fill: impl FnOnce(std::ops::Range<usize>, std::ops::Range<usize>) -> Vec<T>,
    ) -> [T; 4] {
        let (a0, b0) = (a / TILE_CELLS * TILE_CELLS, b / TILE_CELLS * TILE_CELLS);
        let mut tiles = self.tiles.borrow_mut();
        let k = match tiles.iter().position(|t| t.a0 == a0 && t.b0 == b0) {
            Some(k) => k,
            None => {
                let (a1, b1) = (
                    (a0 + TILE_CELLS + 1).min(self.nx),
                    (b0 + TILE_CELLS + 1).min(self.ny),
                );
                let values = fill(a0..a1, b0..b1);
                if tiles.len() == MAX_TILES {
                    tiles.pop();
                }
                tiles.push(Tile {
                    a0,
                    b0,
                    na: a1 - a0,
                    values,
                });
                tiles.len() - 1
            }
        };
        // The tile read last goes first, so the least recently read is the one dropped.
        if k != 0 {
            let t = tiles.remove(k);
            tiles.insert(0, t);
        }
        let t = &tiles[0];
        let at = |a: usize, b: usize| t.values[(b - t.b0) * t.na + (a - t.a0)];
        [at(a, b), at(a + 1, b), at(a, b + 1), at(a + 1, b + 1)]
    }

    /// Bytes its tiles hold now (at most [`MAX_TILES`] tiles, whatever the area).
    pub(crate) fn bytes(&self) -> usize {
        self.tiles
            .borrow()
            .iter()
            .map(|t| t.values.capacity() * std::mem::size_of::<T>())
            .sum()
    }
}

/// Cells kept by a [`RecentCells`]: the three wheels' cells and room for the ones they are
/// leaving (a wheel that stays in its cell while another crosses several keeps its own).
const RECENT_CELLS: usize = 6;

/// One entry of a [`RecentCells`]: a cell `(a, b)` and its value.
type CellSlot<V> = Option<((usize, usize), V)>;

/// What the last few cells asked for gave, by cell index: a wheel stays in its cell of a
/// 0.25 m grid for dozens of steps, so a step finds its cell's corners (or triangles) here
/// instead of looking the tile up and reading it again. A value is a function of its cell
/// alone, so the memo changes no result; the oldest entry makes room.
#[derive(Debug)]
pub(crate) struct RecentCells<V> {
    slots: std::cell::RefCell<[CellSlot<V>; RECENT_CELLS]>,
    next: std::cell::Cell<usize>,
}

/// A copy starts empty: it is a cache.
impl<V: Copy> Clone for RecentCells<V> {
    fn clone(&self) -> Self {
        RecentCells::new()
    }
}

impl<V: Copy> RecentCells<V> {
    /// No cell yet.
    pub(crate) fn new() -> Self {
        RecentCells {
            slots: std::cell::RefCell::new([None; RECENT_CELLS]),
            next: std::cell::Cell::new(0),
        }
    }

    /// The value of `cell`, from the memo or made by `make` (and kept).
    pub(crate) fn get_or(&self, cell: (usize, usize), make: impl FnOnce() -> V) -> V {
        if let Some(v) = self
            .slots
            .borrow()
            .iter()
            .flatten()
            .find_map(|(c, v)| (*c == cell).then_some(*v))
        {
            return v;
        }
        let v = make();
        let k = self.next.get();
        self.slots.borrow_mut()[k] = Some((cell, v));
        self.next.set((k + 1) % RECENT_CELLS);
        v
    }
}

/// The soft layer's strength factor sampled on a grid (bilinear between the nodes):
/// evaluating its waves at every wheel and physics step would cost more than the rest of the
/// wheel's force. The nodes are made in tiles where the wheels ask.
#[derive(Debug, Clone)]
struct StrengthField {
    x0_m: f64,
    y0_m: f64,
    step_m: f64,
    nx: usize,
    ny: usize,
    /// Half the log-strength's variance: `exp(w − σ²/2)` has mean 1.
    half_var: f64,
    waves: Vec<Wave>,
    nodes: NodeTiles<f64>,
    /// The corners of the cells the wheels are in.
    recent: RecentCells<[f64; 4]>,
}

impl StrengthField {
    fn at(&self, x_m: f64, y_m: f64) -> f64 {
        let fx = ((x_m - self.x0_m) / self.step_m).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((y_m - self.y0_m) / self.step_m).clamp(0.0, (self.ny - 1) as f64);
        let (i, j) = (
            (fx as usize).min(self.nx - 2),
            (fy as usize).min(self.ny - 2),
        );
        let (u, v) = (fx - i as f64, fy - j as f64);
        let [f00, f10, f01, f11] = self.recent.get_or((i, j), || {
            self.nodes.corners(i, j, |is, js| {
                let xs: Vec<f64> = is.map(|i| self.x0_m + i as f64 * self.step_m).collect();
                let ys: Vec<f64> = js.map(|j| self.y0_m + j as f64 * self.step_m).collect();
                waves_on_grid(&self.waves, &xs, &ys)
                    .into_iter()
                    .map(|w| (w - self.half_var).exp())
                    .collect()
            })
        });
        (1.0 - v) * ((1.0 - u) * f00 + u * f10) + v * ((1.0 - u) * f01 + u * f11)
    }
}

/// The plane waves of a Gaussian random field (see [`RandomField`]).
pub(crate) fn field_waves(f: &RandomField, stream_name: &str) -> Vec<Wave> {
    if f.sigma <= 0.0 || f.waves == 0 {
        return Vec::new();
    }
    let mut stream = rng::stream(f.seed, stream_name);
    let amplitude = f.sigma * (2.0 / f64::from(f.waves)).sqrt();
    let per_axis = 1.0 / f.correlation_m.max(1e-3);
    (0..f.waves)
        .map(|_| {
            let kx: f64 = StandardNormal.sample(&mut stream);
            let ky: f64 = StandardNormal.sample(&mut stream);
            Wave {
                kx_per_m: kx * per_axis,
                ky_per_m: ky * per_axis,
                phase_rad: stream.random_range(0.0..std::f64::consts::TAU),
                amplitude_m: amplitude,
            }
        })
        .collect()
}

/// The plane waves of a roughness spectrum (see [`RoughnessSpectrum`]): its band split into
/// `n` bands of equal width in log wave number; each band's wave has a wave number drawn
/// log-uniformly inside it, an amplitude `√(2 × the band's variance)` (a sine of amplitude
/// `a` has variance `a²/2`), a random direction and phase.
fn spectrum_waves(sp: &RoughnessSpectrum, n: u32, seed: u64) -> Vec<Wave> {
    let mut stream = rng::stream(seed, "terrain.roughness");
    let (long, short) = (sp.max_wavelength_m, sp.min_wavelength_m);
    let edge = |k: u32| long * (short / long).powf(f64::from(k) / f64::from(n));
    (0..n)
        .map(|k| {
            let (from_m, to_m) = (edge(k), edge(k + 1));
            let u: f64 = stream.random_range(0.0..1.0);
            let wavelength_m = from_m * (to_m / from_m).powf(u);
            let dir: f64 = stream.random_range(0.0..std::f64::consts::TAU);
            let k_per_m = std::f64::consts::TAU / wavelength_m;
            Wave {
                kx_per_m: k_per_m * dir.cos(),
                ky_per_m: k_per_m * dir.sin(),
                phase_rad: stream.random_range(0.0..std::f64::consts::TAU),
                amplitude_m: (2.0 * sp.variance_m2(from_m, to_m)).sqrt(),
            }
        })
        .collect()
}

pub(crate) fn waves_at(waves: &[Wave], x_m: f64, y_m: f64) -> f64 {
    waves
        .iter()
        .map(|w| w.amplitude_m * (w.kx_per_m * x_m + w.ky_per_m * y_m + w.phase_rad).sin())
        .sum()
}

/// [`waves_at`] on every node of the grid `xs × ys` (row-major, `ys` outer). By the
/// angle-sum identity `sin(a + b) = sin a cos b + cos a sin b`, each wave costs one sine and
/// cosine per column and per row instead of one sine per node: baking the fields at
/// start-up was most of a short run's time (equal to [`waves_at`] to rounding).
fn waves_on_grid(waves: &[Wave], xs: &[f64], ys: &[f64]) -> Vec<f64> {
    let nx = xs.len();
    let mut out = vec![0.0; nx * ys.len()];
    let mut columns = vec![(0.0, 0.0); nx];
    for w in waves {
        for (c, &x) in columns.iter_mut().zip(xs) {
            *c = (w.kx_per_m * x).sin_cos();
        }
        for (row, &y) in out.chunks_exact_mut(nx).zip(ys) {
            let (sin_b, cos_b) = (w.ky_per_m * y + w.phase_rad).sin_cos();
            let (a_cos_b, a_sin_b) = (w.amplitude_m * cos_b, w.amplitude_m * sin_b);
            for (h, &(sin_a, cos_a)) in row.iter_mut().zip(&columns) {
                *h += sin_a * a_cos_b + cos_a * a_sin_b;
            }
        }
    }
    out
}

/// Smooth step from 0 at `edge0` to 1 at `edge1` (cubic Hermite), for blending slopes.
fn smoothstep(edge0: f64, edge1: f64, x: f64) -> f64 {
    if edge1 <= edge0 {
        return if x >= edge1 { 1.0 } else { 0.0 };
    }
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Weight of a slope patch at a point: 1 inside, fading to 0 over `blend_m` outside.
fn patch_weight(r: &Rect, blend_m: f64, x: f64, y: f64) -> f64 {
    let wx =
        smoothstep(r.x0_m - blend_m, r.x0_m, x) * (1.0 - smoothstep(r.x1_m, r.x1_m + blend_m, x));
    let wy =
        smoothstep(r.y0_m - blend_m, r.y0_m, y) * (1.0 - smoothstep(r.y1_m, r.y1_m + blend_m, y));
    wx * wy
}

fn slope_rise_m(s: &Slope, x: f64, y: f64) -> f64 {
    let r = &s.region;
    let dx = x.clamp(r.x0_m, r.x1_m) - r.x0_m;
    let dy = y.clamp(r.y0_m, r.y1_m) - r.y0_m;
    (s.grade_x * dx + s.grade_y * dy) * patch_weight(r, s.blend_m, x, y)
}

impl Terrain {
    /// Build the terrain; the roughness waves are drawn from the terrain's own seed.
    pub fn new(spec: &TerrainSpec) -> Self {
        let r = &spec.roughness;
        let mut waves = Vec::new();
        if let Some(sp) = &r.spectrum {
            waves = spectrum_waves(sp, r.waves, r.seed);
        } else if r.sigma_m > 0.0 && r.waves > 0 {
            let mut stream = rng::stream(r.seed, "terrain.roughness");
            let k = std::f64::consts::TAU / r.wavelength_m;
            // Each wave of amplitude a has variance a²/2; n of them sum to sigma².
            let amplitude_m = r.sigma_m * (2.0 / f64::from(r.waves)).sqrt();
            for _ in 0..r.waves {
                let dir: f64 = stream.random_range(0.0..std::f64::consts::TAU);
                // Wavelengths spread over ±30 % so the pattern does not repeat.
                let scale: f64 = stream.random_range(0.7..1.3);
                waves.push(Wave {
                    kx_per_m: k * scale * dir.cos(),
                    ky_per_m: k * scale * dir.sin(),
                    phase_rad: stream.random_range(0.0..std::f64::consts::TAU),
                    amplitude_m,
                });
            }
        }
        let depth_waves = field_waves(&spec.hardpan_depth_field, "terrain.hardpan_depth_field");
        let strength_waves = field_waves(&spec.soil_strength_field, "terrain.soil_strength_field");
        let strength = (!strength_waves.is_empty()).then(|| {
            let a = spec.area;
            let step_m = spec.grid_m.max(0.05);
            let nx = (((a.x1_m - a.x0_m) / step_m).ceil() as usize).max(1) + 1;
            let ny = (((a.y1_m - a.y0_m) / step_m).ceil() as usize).max(1) + 1;
            StrengthField {
                x0_m: a.x0_m,
                y0_m: a.y0_m,
                step_m,
                nx,
                ny,
                half_var: 0.5 * spec.soil_strength_field.sigma.powi(2),
                waves: strength_waves,
                nodes: NodeTiles::new(nx, ny),
                recent: RecentCells::new(),
            }
        });
        Terrain {
            spec: spec.clone(),
            waves,
            depth_waves,
            strength,
        }
    }

    /// The soft layer's strength at a point, as a factor of its ground's nominal soil
    /// (`terrain.soil_strength_field`; 1 without one).
    pub fn soil_strength_at(&self, x_m: f64, y_m: f64) -> f64 {
        self.strength.as_ref().map_or(1.0, |g| g.at(x_m, y_m))
    }

    /// Bytes the strength field's tiles hold now (bounded, whatever the area).
    pub fn tile_bytes(&self) -> usize {
        self.strength.as_ref().map_or(0, |s| s.nodes.bytes())
    }

    /// The specification it was built from.
    pub fn spec(&self) -> &TerrainSpec {
        &self.spec
    }

    /// The ground at a point: the last soil region containing it, or the default.
    pub fn ground_at(&self, x_m: f64, y_m: f64) -> &Ground {
        self.spec
            .soil_regions
            .iter()
            .rev()
            .find(|r| r.region.contains(x_m, y_m))
            .map_or(&self.spec.ground, |r| &r.ground)
    }

    /// Depth of the soft layer over the hardpan before ditches and roughness, metres:
    /// zero on firm ground.
    fn soft_depth_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.ground_at(x_m, y_m).hardpan_depth_m().unwrap_or(0.0)
    }

    /// Height of the soil surface (the top of the ground the wheels sink into), metres.
    pub fn soil_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        let s = &self.spec;
        let mut h = s.base_height_m + s.base_grade_x * x_m + s.base_grade_y * y_m;
        for slope in &s.slopes {
            h += slope_rise_m(slope, x_m, y_m);
        }
        h
    }

    /// Depth of the hidden ditches below the nominal hardpan at a point, metres.
    fn ditch_depth_m(&self, x_m: f64, y_m: f64) -> f64 {
        let mut depth: f64 = 0.0;
        for d in &self.spec.ditches {
            let (ax, ay) = (d.x1_m - d.x0_m, d.y1_m - d.y0_m);
            let len2 = ax * ax + ay * ay;
            let t = if len2 > 0.0 {
                (((x_m - d.x0_m) * ax + (y_m - d.y0_m) * ay) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (px, py) = (d.x0_m + t * ax, d.y0_m + t * ay);
            let dist = ((x_m - px).powi(2) + (y_m - py).powi(2)).sqrt();
            if dist < 0.5 * d.width_m {
                let c = (std::f64::consts::PI * dist / d.width_m).cos();
                depth = depth.max(d.depth_m * c * c);
            }
        }
        depth
    }

    fn roughness_m(&self, x_m: f64, y_m: f64) -> f64 {
        waves_at(&self.waves, x_m, y_m) + waves_at(&self.depth_waves, x_m, y_m)
    }

    /// Height of the hardpan (the firm floor under the soft layer), metres. On firm ground
    /// it is the surface itself.
    pub fn hardpan_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.hardpan_before_waves_m(x_m, y_m) + self.roughness_m(x_m, y_m)
    }

    /// The hardpan without its roughness and depth field's waves, metres.
    fn hardpan_before_waves_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.soil_height_m(x_m, y_m) - self.soft_depth_m(x_m, y_m) - self.ditch_depth_m(x_m, y_m)
    }

    /// [`Self::hardpan_height_m`] on every node of the grid `xs × ys` (row-major, `ys`
    /// outer), the waves summed by `waves_on_grid`: what the physics bakes into its
    /// height field.
    pub fn hardpan_heights_on_grid_m(&self, xs: &[f64], ys: &[f64]) -> Vec<f64> {
        let waves: Vec<Wave> = self
            .waves
            .iter()
            .chain(&self.depth_waves)
            .copied()
            .collect();
        let mut heights = waves_on_grid(&waves, xs, ys);
        for (row, &y) in heights.chunks_exact_mut(xs.len()).zip(ys) {
            for (h, &x) in row.iter_mut().zip(xs) {
                *h += self.hardpan_before_waves_m(x, y);
            }
        }
        heights
    }

    /// Gradient of the soil surface `(∂h/∂x, ∂h/∂y)`, by central differences over 1 cm.
    pub fn soil_gradient(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let e = 0.005;
        (
            (self.soil_height_m(x_m + e, y_m) - self.soil_height_m(x_m - e, y_m)) / (2.0 * e),
            (self.soil_height_m(x_m, y_m + e) - self.soil_height_m(x_m, y_m - e)) / (2.0 * e),
        )
    }
}

/// What the physics asks of a terrain at a point `(x_m, y_m)` of the field frame.
pub trait TerrainQuery {
    /// Height of the soil surface (the top of the ground the wheels sink into), metres.
    fn soil_height_m(&self, x_m: f64, y_m: f64) -> f64;
    /// Gradient of the soil surface `(∂h/∂x, ∂h/∂y)`.
    fn soil_gradient(&self, x_m: f64, y_m: f64) -> (f64, f64);
    /// Height of the hardpan (the firm floor under the soft layer), metres.
    fn hardpan_height_m(&self, x_m: f64, y_m: f64) -> f64;
    /// The ground (its soil and hardpan parameters) at a point.
    fn ground_at(&self, x_m: f64, y_m: f64) -> &Ground;
    /// The soft layer's strength at a point, as a factor of its ground's nominal soil.
    fn soil_strength_at(&self, x_m: f64, y_m: f64) -> f64;

    /// The soil surface at a point: height and gradient, read together.
    fn surface_at(&self, x_m: f64, y_m: f64) -> Surface {
        Surface {
            height_m: self.soil_height_m(x_m, y_m),
            gradient: self.soil_gradient(x_m, y_m),
        }
    }

    /// The soil at a point: the ground and its strength factor, as the tyre law takes them.
    fn soil_at(&self, x_m: f64, y_m: f64) -> Soil<'_> {
        Soil {
            ground: self.ground_at(x_m, y_m),
            strength: self.soil_strength_at(x_m, y_m),
        }
    }
}

/// The soil surface at a point ([`TerrainQuery::surface_at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Height, metres.
    pub height_m: f64,
    /// `(∂h/∂x, ∂h/∂y)`.
    pub gradient: (f64, f64),
}

impl Surface {
    /// The unit normal, up.
    pub fn normal(&self) -> Vector3<f64> {
        let (gx, gy) = self.gradient;
        Vector3::new(-gx, -gy, 1.0).normalize()
    }
}

/// The soil at a point ([`TerrainQuery::soil_at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Soil<'a> {
    /// The ground's parameters.
    pub ground: &'a Ground,
    /// The soft layer's strength factor (1: the ground's nominal soil).
    pub strength: f64,
}

impl TerrainQuery for Terrain {
    fn soil_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        Terrain::soil_height_m(self, x_m, y_m)
    }

    fn soil_gradient(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        Terrain::soil_gradient(self, x_m, y_m)
    }

    fn hardpan_height_m(&self, x_m: f64, y_m: f64) -> f64 {
        Terrain::hardpan_height_m(self, x_m, y_m)
    }

    fn ground_at(&self, x_m: f64, y_m: f64) -> &Ground {
        Terrain::ground_at(self, x_m, y_m)
    }

    fn soil_strength_at(&self, x_m: f64, y_m: f64) -> f64 {
        Terrain::soil_strength_at(self, x_m, y_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenarios::terrain::{Ditch, RandomField, Roughness, RoughnessSpectrum};

    fn flat() -> TerrainSpec {
        TerrainSpec::default()
    }

    /// The SD of the hardpan's height about its nominal depth, sampled on an `n × n` grid
    /// of 0.37 m by 0.41 m.
    fn sampled_sd_m(t: &Terrain, spec: &TerrainSpec, n: u32) -> f64 {
        let depth = spec.ground.hardpan_depth_m().unwrap();
        let (mut sum, mut sum2, mut count) = (0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let r = t.hardpan_height_m(f64::from(i) * 0.37, f64::from(j) * 0.41) + depth;
                sum += r;
                sum2 += r * r;
                count += 1.0;
            }
        }
        (sum2 / count - (sum / count).powi(2)).sqrt()
    }

    #[test]
    fn the_baked_grid_is_the_pointwise_hardpan() {
        let mut spec = flat();
        spec.roughness.sigma_m = 0.02;
        spec.roughness.waves = 8;
        spec.hardpan_depth_field = RandomField {
            sigma: 0.04,
            correlation_m: 5.0,
            waves: 16,
            seed: 3,
            per_run: false,
        };
        spec.ditches.push(Ditch {
            x0_m: 1.0,
            y0_m: 0.0,
            x1_m: 1.0,
            y1_m: 9.0,
            depth_m: 0.08,
            width_m: 0.8,
        });
        let t = Terrain::new(&spec);
        let xs: Vec<f64> = (0..40).map(|i| -3.0 + 0.25 * f64::from(i)).collect();
        let ys: Vec<f64> = (0..30).map(|j| 12.0 - 0.37 * f64::from(j)).collect();
        let grid = t.hardpan_heights_on_grid_m(&xs, &ys);
        assert_eq!(grid.len(), xs.len() * ys.len());
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                let d = grid[j * xs.len() + i] - t.hardpan_height_m(x, y);
                assert!(d.abs() < 1e-12, "({x}, {y}): {d}");
            }
        }
    }

    /// The strength field's tiles give every point the value of the whole grid made at once
    /// (as the field was built before it was tiled), bit for bit, across tile edges, and keep
    /// no more than their cap.
    #[test]
    fn the_tiled_strength_field_is_the_whole_grid_bit_for_bit() {
        let mut spec = flat();
        spec.area = Rect {
            x0_m: -5.0,
            y0_m: -5.0,
            x1_m: 45.0,
            y1_m: 75.0,
        };
        spec.soil_strength_field = RandomField {
            sigma: 0.3,
            correlation_m: 3.0,
            waves: 64,
            seed: 9,
            per_run: false,
        };
        let t = Terrain::new(&spec);
        let f = t.strength.as_ref().unwrap();
        let xs: Vec<f64> = (0..f.nx).map(|i| f.x0_m + i as f64 * f.step_m).collect();
        let ys: Vec<f64> = (0..f.ny).map(|j| f.y0_m + j as f64 * f.step_m).collect();
        let whole: Vec<f64> = waves_on_grid(&f.waves, &xs, &ys)
            .into_iter()
            .map(|w| (w - f.half_var).exp())
            .collect();
        let at = |x_m: f64, y_m: f64| {
            let fx = ((x_m - f.x0_m) / f.step_m).clamp(0.0, (f.nx - 1) as f64);
            let fy = ((y_m - f.y0_m) / f.step_m).clamp(0.0, (f.ny - 1) as f64);
            let (i, j) = ((fx as usize).min(f.nx - 2), (fy as usize).min(f.ny - 2));
            let (u, v) = (fx - i as f64, fy - j as f64);
            let g = |i: usize, j: usize| whole[j * f.nx + i];
            (1.0 - v) * ((1.0 - u) * g(i, j) + u * g(i + 1, j))
                + v * ((1.0 - u) * g(i, j + 1) + u * g(i + 1, j + 1))
        };
        for k in 0..20_000 {
            // A walk over the whole area and past its edges, crossing tiles both ways.
            let s = f64::from(k);
            let (x, y) = (-6.0 + (s * 0.0731) % 52.0, -6.0 + (s * 0.1173) % 82.0);
            assert_eq!(
                t.soil_strength_at(x, y).to_bits(),
                at(x, y).to_bits(),
                "({x}, {y})"
            );
        }
        let cap = MAX_TILES * (TILE_CELLS + 1).pow(2) * std::mem::size_of::<f64>();
        assert!(
            t.tile_bytes() > 0 && t.tile_bytes() <= cap,
            "{} bytes",
            t.tile_bytes()
        );
    }

    #[test]
    fn flat_paddy_has_its_hardpan_at_the_soft_layer_depth() {
        let t = Terrain::new(&flat());
        let depth = flat().ground.hardpan_depth_m().unwrap();
        assert_eq!(t.soil_height_m(3.0, 4.0), 0.0);
        assert!((t.hardpan_height_m(3.0, 4.0) + depth).abs() < 1e-12);
    }

    #[test]
    fn a_ditch_lowers_only_the_hardpan() {
        let mut spec = flat();
        spec.ditches.push(Ditch {
            x0_m: 5.0,
            y0_m: 0.0,
            x1_m: 5.0,
            y1_m: 20.0,
            depth_m: 0.1,
            width_m: 0.6,
        });
        let t = Terrain::new(&spec);
        let depth = spec.ground.hardpan_depth_m().unwrap();
        assert!((t.hardpan_height_m(5.0, 10.0) + depth + 0.1).abs() < 1e-12);
        assert!((t.hardpan_height_m(5.15, 10.0) + depth + 0.05).abs() < 1e-12);
        assert!((t.hardpan_height_m(5.4, 10.0) + depth).abs() < 1e-12);
        assert_eq!(t.soil_height_m(5.0, 10.0), 0.0, "hidden under the soil");
    }

    #[test]
    fn slopes_are_continuous_and_tilt_inside() {
        let mut spec = flat();
        spec.slopes.push(Slope {
            region: Rect {
                x0_m: 0.0,
                y0_m: 10.0,
                x1_m: 10.0,
                y1_m: 20.0,
            },
            grade_x: 0.05,
            grade_y: 0.0,
            blend_m: 2.0,
        });
        let t = Terrain::new(&spec);
        assert!((t.soil_height_m(4.0, 15.0) - 0.2).abs() < 1e-12);
        assert!((t.soil_gradient(4.0, 15.0).0 - 0.05).abs() < 1e-9);
        assert_eq!(t.soil_height_m(4.0, 5.0), 0.0, "far outside");
        let mut prev = t.soil_height_m(4.0, 6.0);
        for k in 1..=400 {
            let h = t.soil_height_m(4.0, 6.0 + f64::from(k) * 0.01);
            assert!((h - prev).abs() < 2e-3, "jump at {k}");
            prev = h;
        }
    }

    #[test]
    fn the_depth_field_has_its_sigma_and_its_correlation() {
        let mut spec = flat();
        spec.area = Rect {
            x0_m: 0.0,
            y0_m: 0.0,
            x1_m: 400.0,
            y1_m: 400.0,
        };
        spec.hardpan_depth_field = RandomField {
            sigma: 0.03,
            correlation_m: 8.0,
            waves: 64,
            seed: 3,
            per_run: false,
        };
        let t = Terrain::new(&spec);
        let depth = spec.ground.hardpan_depth_m().unwrap();
        let at = |x: f64, y: f64| t.hardpan_height_m(x, y) + depth;
        // Over a field 50 correlation lengths wide: the SD, and the correlation at one ℓ,
        // exp(−1/2) = 0.61 for the Gaussian covariance.
        let (mut s2, mut c, mut n) = (0.0, 0.0, 0.0);
        for i in 0..150 {
            for j in 0..150 {
                let (x, y) = (f64::from(i) * 2.3 + 10.0, f64::from(j) * 2.3 + 10.0);
                s2 += at(x, y).powi(2);
                c += at(x, y) * at(x + 8.0, y);
                n += 1.0;
            }
        }
        let sd = (s2 / n).sqrt();
        assert!((sd - 0.03).abs() < 0.006, "sd {sd}");
        let rho = c / s2;
        assert!(
            (rho - (-0.5f64).exp()).abs() < 0.15,
            "correlation at ℓ {rho}"
        );
    }

    #[test]
    fn the_strength_field_is_log_normal_about_one() {
        let mut spec = flat();
        spec.soil_strength_field = RandomField {
            sigma: 0.3,
            correlation_m: 3.0,
            waves: 64,
            seed: 9,
            per_run: false,
        };
        let t = Terrain::new(&spec);
        let (mut sum, mut logs2, mut n) = (0.0, 0.0, 0.0);
        for i in 0..100 {
            for j in 0..250 {
                let f = t.soil_strength_at(f64::from(i) * 0.29 - 4.0, f64::from(j) * 0.31 - 4.0);
                assert!(f > 0.0);
                sum += f;
                logs2 += (f.ln() + 0.045).powi(2);
                n += 1.0;
            }
        }
        assert!((sum / n - 1.0).abs() < 0.1, "mean {}", sum / n);
        assert!(((logs2 / n).sqrt() - 0.3).abs() < 0.08);
        assert_eq!(Terrain::new(&flat()).soil_strength_at(1.0, 2.0), 1.0);
    }

    #[test]
    fn roughness_has_its_sigma_and_its_seed() {
        let mut spec = flat();
        spec.roughness = Roughness {
            sigma_m: 0.02,
            wavelength_m: 3.0,
            spectrum: None,
            waves: 16,
            seed: 5,
            per_run: false,
        };
        let t = Terrain::new(&spec);
        let sd = sampled_sd_m(&t, &spec, 200);
        assert!((sd - 0.02).abs() < 0.004, "sigma {sd}");
        assert_eq!(Terrain::new(&spec), t);
        spec.roughness.seed = 6;
        assert_ne!(
            Terrain::new(&spec).hardpan_height_m(1.0, 1.0),
            t.hardpan_height_m(1.0, 1.0)
        );
    }

    /// A measured spectrum's waves give the height the spectrum's variance, and the long
    /// waves most of it (the spectrum falls with wave number).
    #[test]
    fn a_spectrum_roughness_has_the_spectrums_sigma() {
        let mut spec = flat();
        spec.roughness = Roughness {
            spectrum: Some(RoughnessSpectrum {
                psd_m3: 645e-6,
                waviness: 1.24,
                min_wavelength_m: 0.5,
                max_wavelength_m: 5.0,
            }),
            waves: 24,
            seed: 5,
            ..Roughness::default()
        };
        let t = Terrain::new(&spec);
        let sigma = spec.roughness.sigma_of_height_m();
        let laid: f64 = t.waves.iter().map(|w| w.amplitude_m.powi(2) / 2.0).sum();
        assert!(
            (laid / sigma.powi(2) - 1.0).abs() < 1e-12,
            "{laid} against {sigma}²"
        );
        let long = t.waves[0].amplitude_m;
        assert!(t.waves.iter().all(|w| w.amplitude_m <= long));
        // Sampled over a large area the height's SD is the spectrum's.
        let sd = sampled_sd_m(&t, &spec, 300);
        assert!((sd / sigma - 1.0).abs() < 0.15, "sd {sd} against {sigma}");
    }
}
