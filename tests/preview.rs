//! `runup check --preview`: the set-up picture shows the wave-maker, the fluid and the terrain
//! where they are (checked on the built-in default scene's pixels), and writes a readable PNG.

mod common;

use runup::preview::{render, write};
use runup_scene::{prepare, Source};
use runup_state::Kind;

#[test]
fn preview_puts_wave_maker_fluid_and_land_where_they_are() {
    let p = prepare(&Source::Builtin, &[]).unwrap();
    let v = render(&p).unwrap();
    assert_eq!(v.rgb.len(), (3 * v.width * v.height) as usize);
    // The wave-maker line's midpoint is drawn red.
    let w = p.generated.wavemaker.as_ref().unwrap().line;
    let mid = ((w.start[0] + w.end[0]) / 2.0, (w.start[1] + w.end[1]) / 2.0);
    let [r, g, b] = v.rgb_at(v.pixel_of(mid.0, mid.1));
    assert!(r > 180 && g < 80 && b < 80, "wave-maker pixel {r} {g} {b}");
    // Under the fluid the sea is tinted cyan (blue and green over red); check every 50th
    // fluid particle away from the piston and the shore line.
    let st = &p.generated.particles;
    let dem = p.dem.as_ref().unwrap();
    let mut checked = 0;
    for k in (0..st.len())
        .filter(|&k| st.kind[k] == Kind::Fluid)
        .step_by(50)
    {
        let q = st.pos[k];
        let t = dem.height_at(q.x, q.y).unwrap();
        // Nor under the walls' grey frame (5 px wide on the DEM's edges): the water reaches
        // the walls (a support deep, outside the DEM's extent), so its first column is there.
        let (x0, x1, y0, y1) = dem.extent();
        let edge = (q.x - x0).min(x1 - q.x).min(q.y - y0).min(y1 - q.y);
        // Nor on the paddle's stroke (drawn from its line to where it stops, 280 m on).
        let stroke = q.y - w.start[1];
        if (-100.0..400.0).contains(&stroke) || t > -20.0 || edge < 50.0 {
            continue;
        }
        let [r, g, b] = v.rgb_at(v.pixel_of(q.x, q.y));
        // Untinted deep water is dark blue (green < 70); tinted, green > 100.
        assert!(g > 100 && b > 150 && r < 110, "fluid at {q:?}: {r} {g} {b}");
        checked += 1;
    }
    assert!(checked > 10, "{checked}");
    // The highest terrain is land-coloured, not blue.
    let (i, _) = dem
        .z
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    let (x, y) = dem.node_xy(i % dem.grid.ncols, i / dem.grid.ncols);
    let [r, _, b] = v.rgb_at(v.pixel_of(x, y));
    assert!(r >= b, "summit {r} {b}");
}

#[test]
fn preview_writes_a_png_and_refuses_a_tank() {
    let p = prepare(&Source::Builtin, &[]).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("setup.png");
    write(&p, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let v = render(&p).unwrap();
    // IHDR: width and height, big-endian, at bytes 16..24.
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((w, h), (v.width, v.height));
    let tank = common::scene(&common::tank(
        [1.0, 1.0, 1.0],
        [[0.0, 0.0, 0.0], [0.5, 1.0, 0.5]],
        0.1,
        1.0,
        "",
    ));
    let e = render(&tank).err().unwrap().to_string();
    assert!(e.contains("--preview") && e.contains("tank"), "{e}");
}
