//! A grain map: a canonical grain id per site (MODEL.md section 5), its statistics, and
//! its files: CSV of integer ids and PNG with one colour per grain.
//!
//! A grain is a connected cluster of sites (through lattice bonds) with the same id or
//! colour. Ids are canonical: `0..n_grains`, numbered in the order of each grain's first
//! site `p = j * nx + i`, so a map written and read back gives the same ids exactly.

use crate::error::{Error, Result};
use crate::lattice::Lattice;

/// Area of one lattice site in units of `r0^2`.
pub fn site_area() -> f64 {
    3f64.sqrt() / 2.0
}

/// A grain id for every site of an `nx` x `ny` lattice, canonical (see the module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GrainMap {
    /// Sites per row.
    pub nx: usize,
    /// Rows; row 0 is the impacted surface.
    pub ny: usize,
    /// Grain of site `p = j * nx + i`.
    pub ids: Vec<u32>,
    /// Number of grains (`max id + 1`).
    pub n_grains: usize,
}

impl GrainMap {
    /// The canonical map of an arbitrary labelling: connected clusters of equal labels.
    pub fn from_labels(lattice: &Lattice, labels: &[u32]) -> Self {
        let pairs = lattice.bonds.iter().map(|b| (b.p as usize, b.q as usize));
        let (ids, n_grains) = cluster_ids(labels, pairs);
        GrainMap {
            nx: lattice.nx,
            ny: lattice.ny,
            ids,
            n_grains,
        }
    }

    /// Mean grain area in units of `r0^2`.
    pub fn mean_area(&self) -> f64 {
        self.ids.len() as f64 * site_area() / self.n_grains as f64
    }

    /// Mean grain radius `sqrt(mean area / pi)` in units of `r0`.
    pub fn mean_radius(&self) -> f64 {
        (self.mean_area() / std::f64::consts::PI).sqrt()
    }

    /// Number of sites of each grain.
    pub fn grain_sizes(&self) -> Vec<usize> {
        let mut s = vec![0; self.n_grains];
        for &g in &self.ids {
            s[g as usize] += 1;
        }
        s
    }

    /// Whether bond `b` joins two grains.
    pub fn is_boundary(&self, lattice: &Lattice, b: usize) -> bool {
        let bond = lattice.bonds[b];
        self.ids[bond.p as usize] != self.ids[bond.q as usize]
    }

    /// Number of bonds joining two grains.
    pub fn n_boundary_bonds(&self, lattice: &Lattice) -> usize {
        (0..lattice.n_bonds())
            .filter(|&b| self.is_boundary(lattice, b))
            .count()
    }

    /// The map as CSV: `ny` lines of `nx` comma-separated ids, line 0 = row 0 (impacted surface).
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.ids.len() * 4);
        for row in self.ids.chunks(self.nx) {
            for (i, id) in row.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                s.push_str(&id.to_string());
            }
            s.push('\n');
        }
        s
    }

    /// Reads a CSV of integer ids (`ny` rows of `nx`; commas, semicolons or whitespace
    /// between ids; blank lines and lines starting with `#` ignored). `key` names the
    /// setting in errors.
    pub fn from_csv(lattice: &Lattice, text: &str, key: &str) -> Result<Self> {
        let (labels, rows) = id_rows(text, lattice.nx, key)?;
        if rows != lattice.ny {
            return Err(Error::config(
                key,
                format!(
                    "has {rows} rows of ids; it must have lattice.ny = {} rows",
                    lattice.ny
                ),
            ));
        }
        Ok(Self::from_labels(lattice, &labels))
    }

    /// The map as an RGB image of about `pixels_per_spacing` pixels per `r0`, each pixel
    /// the colour of the grain of its nearest site (one distinct colour per grain).
    pub fn to_image(&self, lattice: &Lattice, pixels_per_spacing: f64) -> image::RgbImage {
        let (w, h) = map_image_size(lattice, pixels_per_spacing);
        let [ex, ey] = lattice.extent();
        image::RgbImage::from_fn(w, h, |px, py| {
            let x = (px as f64 + 0.5) / w as f64 * ex;
            let y = (py as f64 + 0.5) / h as f64 * ey;
            let p = nearest_site(lattice, x, y);
            image::Rgb(grain_colour(self.ids[p]))
        })
    }

    /// The map as PNG bytes (see [`GrainMap::to_image`]).
    pub fn to_png(&self, lattice: &Lattice) -> Result<Vec<u8>> {
        let img = self.to_image(lattice, 4.0);
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, image::ImageFormat::Png)
            .map_err(|e| Error::Other(format!("PNG encoding failed: {e}")))?;
        Ok(out.into_inner())
    }

    /// Reads a grain map from an image: each site takes the colour of the pixel at its
    /// position scaled to the image (the sites' bounding box spans the whole image, row 0
    /// at the top), and each connected cluster of one colour is a grain.
    pub fn from_image(lattice: &Lattice, img: &image::RgbaImage) -> Self {
        let ext = lattice.extent();
        let labels: Vec<u32> = (0..lattice.n_particles())
            .map(|p| pixel_label(img, lattice.site(p), ext))
            .collect();
        Self::from_labels(lattice, &labels)
    }

    /// Reads a PNG (or any format the image crate decodes) from bytes.
    pub fn from_png(lattice: &Lattice, bytes: &[u8], key: &str) -> Result<Self> {
        let img = image::load_from_memory(bytes)
            .map_err(|e| Error::config(key, format!("is not a readable PNG image: {e}")))?;
        Ok(Self::from_image(lattice, &img.to_rgba8()))
    }

    /// Reads a map file: `.png` as an image, `.csv` or `.txt` as ids.
    pub fn read(lattice: &Lattice, path: &std::path::Path, key: &str) -> Result<Self> {
        let allowed = ".png (one colour per grain) or .csv (ny rows of nx integer ids)";
        match read_map_file(path, key, allowed)? {
            MapFile::Image(img) => Ok(Self::from_image(lattice, &img)),
            MapFile::Text(text) => Self::from_csv(lattice, &text, key),
        }
    }
}

/// A grain-map file's content: a picture, or a text of integer ids.
pub(crate) enum MapFile {
    /// A `.png` (or any format the image crate decodes), decoded.
    Image(image::RgbaImage),
    /// A `.csv` or `.txt`.
    Text(String),
}

/// Reads the map file at `path` (`key` names the setting in errors; `allowed` describes
/// the files a lattice takes, for any other extension).
pub(crate) fn read_map_file(path: &std::path::Path, key: &str, allowed: &str) -> Result<MapFile> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let bytes = std::fs::read(path)
        .map_err(|e| Error::config(key, format!("cannot read {}: {e}", path.display())))?;
    match ext.as_str() {
        "png" => Ok(MapFile::Image(
            image::load_from_memory(&bytes)
                .map_err(|e| Error::config(key, format!("is not a readable PNG image: {e}")))?
                .to_rgba8(),
        )),
        "csv" | "txt" => String::from_utf8(bytes)
            .map(MapFile::Text)
            .map_err(|_| Error::config(key, format!("{} is not UTF-8 text", path.display()))),
        _ => Err(Error::config(
            key,
            format!("{}: allowed map files are {allowed}", path.display()),
        )),
    }
}

/// The integer ids of a map's text, row after row, and the number of rows: every row of
/// `nx` ids (commas, semicolons or whitespace between them; blank lines and lines starting
/// with `#` ignored). `key` names the setting in errors.
pub(crate) fn id_rows(text: &str, nx: usize, key: &str) -> Result<(Vec<u32>, usize)> {
    let mut labels = Vec::new();
    let mut rows = 0;
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let row: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .collect();
        if row.len() != nx {
            return Err(Error::config(
                key,
                format!(
                    "line {} has {} ids; every row must have lattice.nx = {nx} ids",
                    ln + 1,
                    row.len(),
                ),
            ));
        }
        for t in row {
            let v: u32 = t.parse().map_err(|_| {
                Error::config(
                    key,
                    format!(
                        "line {}: {t:?} is not a grain id (an integer in 0..=4294967295)",
                        ln + 1
                    ),
                )
            })?;
            labels.push(v);
        }
        rows += 1;
    }
    Ok((labels, rows))
}

/// The colour of an image's pixel at `x` (the bounding box `[0, ext]` scaled to the whole
/// image, first pixel row at y = 0) as one integer label.
pub(crate) fn pixel_label(img: &image::RgbaImage, x: [f64; 2], ext: [f64; 2]) -> u32 {
    let (w, h) = img.dimensions();
    let px = ((x[0] / ext[0] * w as f64) as u32).min(w - 1);
    let py = ((x[1] / ext[1] * h as f64) as u32).min(h - 1);
    u32::from_be_bytes(img.get_pixel(px, py).0)
}

/// Size in pixels of a written map image.
pub fn map_image_size(lattice: &Lattice, pixels_per_spacing: f64) -> (u32, u32) {
    let [ex, ey] = lattice.extent();
    let s = pixels_per_spacing / lattice.spacing;
    (
        ((ex * s).round() as u32).max(lattice.nx as u32),
        ((ey * s).round() as u32).max(lattice.ny as u32),
    )
}

/// The site nearest to the point `(x, y)`, m.
pub fn nearest_site(lattice: &Lattice, x: f64, y: f64) -> usize {
    let h = 3f64.sqrt() / 2.0 * lattice.spacing;
    let j0 = (y / h).round() as i64;
    let mut best = (f64::INFINITY, 0usize);
    for j in (j0 - 1).max(0)..=(j0 + 1).min(lattice.ny as i64 - 1) {
        let shift = (j % 2) as f64 * 0.5;
        let i0 = (x / lattice.spacing - shift).round() as i64;
        for i in (i0 - 1).max(0)..=(i0 + 1).min(lattice.nx as i64 - 1) {
            let p = j as usize * lattice.nx + i as usize;
            let [sx, sy] = lattice.site(p);
            let d = (sx - x).powi(2) + (sy - y).powi(2);
            if d < best.0 {
                best = (d, p);
            }
        }
    }
    best.1
}

/// A distinct colour for every id below 2^24 (a bijection of the 24-bit range), spread so
/// that consecutive ids look different, never pure black or white for small ids.
pub fn grain_colour(id: u32) -> [u8; 3] {
    let v = (id.wrapping_add(1).wrapping_mul(0x9E_3779) ^ 0x5A_A5A5) & 0xFF_FFFF;
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// Grain ids `0..n` of the connected clusters of sites with the same label, over the
/// neighbour pairs `pairs`, numbered in order of their first site; and their number.
pub fn cluster_ids(
    labels: &[u32],
    pairs: impl Iterator<Item = (usize, usize)>,
) -> (Vec<u32>, usize) {
    let n = labels.len();
    let mut uf = UnionFind::new(n);
    for (p, q) in pairs {
        if labels[p] == labels[q] {
            uf.union(p, q);
        }
    }
    let mut id_of_root = vec![u32::MAX; n];
    let mut ids = vec![0u32; n];
    let mut next = 0u32;
    for (p, id) in ids.iter_mut().enumerate() {
        let r = uf.find(p);
        if id_of_root[r] == u32::MAX {
            id_of_root[r] = next;
            next += 1;
        }
        *id = id_of_root[r];
    }
    (ids, next as usize)
}

/// Union-find with path halving and union by size.
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    /// Root of `x`.
    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] as usize != x {
            let g = self.parent[self.parent[x] as usize];
            self.parent[x] = g;
            x = g as usize;
        }
        x
    }

    /// Joins the sets of `a` and `b`.
    pub fn union(&mut self, a: usize, b: usize) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a as u32;
        self.size[a] += self.size[b];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_ids_follow_connected_clusters() {
        let l = Lattice::new(4, 3, 1.0).unwrap();
        // Label 7 in two disconnected pieces becomes two grains.
        let labels = [7, 7, 1, 7, 1, 1, 1, 1, 1, 1, 1, 1];
        let m = GrainMap::from_labels(&l, &labels);
        assert_eq!(m.n_grains, 3);
        assert_eq!(m.ids, vec![0, 0, 1, 2, 1, 1, 1, 1, 1, 1, 1, 1]);
    }

    #[test]
    fn bad_csv_names_the_key() {
        let l = Lattice::new(3, 2, 1.0).unwrap();
        let e = GrainMap::from_csv(&l, "0,0,0\n", "microstructure.grains.map")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("microstructure.grains.map") && e.contains("lattice.ny = 2"),
            "{e}"
        );
        let e = GrainMap::from_csv(&l, "0,0\n1,1\n", "microstructure.grains.map")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lattice.nx = 3"), "{e}");
        let e = GrainMap::from_csv(&l, "0,x,0\n1,1,1\n", "microstructure.grains.map")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a grain id"), "{e}");
        assert!(GrainMap::from_csv(&l, "# ids\n0 0 1\n\n1;1;1\n", "k").is_ok());
    }

    #[test]
    fn colours_are_distinct() {
        let mut seen = std::collections::HashSet::new();
        for id in 0..100_000 {
            assert!(seen.insert(grain_colour(id)));
        }
    }
}
