//! Ocean selection: which water columns of a coast are the sea the wave-maker drives.
//!
//! A column is *wet* where the terrain lies below sea level. The ocean is the set of wet
//! columns connected to a seed column through wet neighbours (4-connected on the fluid
//! lattice, and the terrain halfway between two neighbours must be below sea level too, so a
//! ridge narrower than the lattice spacing still separates). Inland basins below sea level that
//! no water path reaches stay dry, as they are before a tsunami.

use runup_dem::Dem;

use crate::GenerateError;

/// The lattice columns (x fastest) that are ocean: wet and connected to the seed.
///
/// `seed`: a local `[x, y]` in the sea (scene key `particles.ocean_seed`); `None` takes the
/// deepest wet column that `allowed` accepts (for a coast with a wave-maker: the deepest column
/// on its stroke side). The seed snaps to the nearest lattice column.
pub(crate) fn ocean_columns(
    dem: &Dem,
    xs: &[f64],
    ys: &[f64],
    sea: f64,
    seed: Option<[f64; 2]>,
    allowed: &dyn Fn(f64, f64) -> bool,
) -> Result<Vec<bool>, GenerateError> {
    let nx = xs.len();
    let depth_at = |i: usize, j: usize| dem.height_at(xs[i], ys[j]).filter(|&t| t < sea);
    let wet: Vec<Option<f64>> = (0..ys.len())
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| depth_at(i, j))
        .collect();
    let start = match seed {
        Some([x, y]) => {
            let nearest = |v: &[f64], q: f64| {
                (0..v.len())
                    .min_by(|&a, &b| (v[a] - q).abs().total_cmp(&(v[b] - q).abs()))
                    .unwrap_or(0)
            };
            let (i, j) = (nearest(xs, x), nearest(ys, y));
            if wet.get(j * nx + i).copied().flatten().is_none() {
                let t = dem.height_at(x, y);
                return Err(GenerateError::NoFluid(format!(
                    "particles.ocean_seed = [{x}, {y}] is not in the sea (terrain {}, sea_level \
                     {sea} m); give a local point where the terrain is below sea level",
                    t.map_or("outside the DEM".to_string(), |t| format!("z = {t:.2} m"))
                )));
            }
            j * nx + i
        }
        None => {
            let deepest = wet
                .iter()
                .enumerate()
                .filter(|(k, _)| allowed(xs[k % nx], ys[k / nx]))
                .filter_map(|(k, t)| t.map(|t| (k, t)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match deepest {
                Some((k, _)) => k,
                None => return Ok(vec![false; wet.len()]),
            }
        }
    };
    let mut ocean = vec![false; wet.len()];
    let mut stack = vec![start];
    ocean[start] = true;
    while let Some(k) = stack.pop() {
        let (i, j) = (k % nx, k / nx);
        let steps = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)];
        for (di, dj) in steps {
            let (a, b) = (i as i64 + di, j as i64 + dj);
            if a < 0 || b < 0 || a as usize >= nx || b as usize >= ys.len() {
                continue;
            }
            let n = b as usize * nx + a as usize;
            if ocean[n] || wet[n].is_none() {
                continue;
            }
            let mid = dem.height_at(
                0.5 * (xs[i] + xs[a as usize]),
                0.5 * (ys[j] + ys[b as usize]),
            );
            if mid.is_some_and(|t| t < sea) {
                ocean[n] = true;
                stack.push(n);
            }
        }
    }
    Ok(ocean)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Sea in the south (y < 200 m), land rising north, and a closed basin down to -30 m
    /// centred at (300, 350) with a rim at +6 m.
    pub(crate) fn basin_coast(x: f64, y: f64) -> f64 {
        let land = -50.0 + 0.25 * y; // shoreline at y = 200
        let r = ((x - 300.0).powi(2) + (y - 350.0).powi(2)).sqrt();
        if r < 60.0 {
            -30.0 + 36.0 * (r / 60.0).powi(2)
        } else {
            land
        }
    }

    fn axis(n: usize, d: f64) -> Vec<f64> {
        (0..n).map(|i| d / 2.0 + i as f64 * d).collect()
    }

    #[test]
    fn inland_basin_below_sea_level_stays_dry() {
        let dem = Dem::from_fn(60, 50, 10.0, basin_coast);
        let (xs, ys) = (axis(30, 20.0), axis(25, 20.0));
        let ocean = ocean_columns(&dem, &xs, &ys, 0.0, None, &|_, _| true).unwrap();
        let at = |x: f64, y: f64| {
            let i = xs.iter().position(|&v| (v - x).abs() < 1e-9).unwrap();
            let j = ys.iter().position(|&v| (v - y).abs() < 1e-9).unwrap();
            ocean[j * xs.len() + i]
        };
        assert!(
            !at(310.0, 350.0),
            "the basin's floor is below sea level but dry"
        );
        assert!(dem.height_at(310.0, 350.0).unwrap() < 0.0);
        assert!(at(310.0, 110.0), "the sea is ocean");
        // Every wet column south of the shoreline is ocean; none north of it.
        for (k, &o) in ocean.iter().enumerate() {
            let (x, y) = (xs[k % xs.len()], ys[k / xs.len()]);
            assert_eq!(o, y < 200.0, "({x}, {y})");
        }
        // Seeded in the basin, only the basin fills.
        let inland = ocean_columns(&dem, &xs, &ys, 0.0, Some([300.0, 350.0]), &|_, _| true);
        let inland = inland.unwrap();
        assert!(inland.iter().any(|&o| o));
        for (k, &o) in inland.iter().enumerate() {
            let (x, y) = (xs[k % xs.len()], ys[k / xs.len()]);
            assert_eq!(
                o,
                dem.height_at(x, y).unwrap() < 0.0 && y > 250.0,
                "({x}, {y})"
            );
        }
        // A seed on land is an error naming the key.
        let e = ocean_columns(&dem, &xs, &ys, 0.0, Some([100.0, 450.0]), &|_, _| true);
        assert!(e.unwrap_err().to_string().contains("particles.ocean_seed"));
    }
}
