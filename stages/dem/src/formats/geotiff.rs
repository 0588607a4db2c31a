//! Single-band GeoTIFF elevation grids, read with the `tiff` crate.
//!
//! Samples of type int16, int32, float32 or float64 (uint8/uint16 too), north row first. The
//! georeference comes from ModelPixelScale (33550) and ModelTiepoint (33922), or from a
//! ModelTransformation (34264) without rotation (one with rotation or shear terms is refused);
//! the GeoKey directory (34735, see `geokeys.rs`) says whether the model is geographic
//! (GTModelTypeGeoKey = 2) or projected (1), whether a tiepoint names a pixel's corner
//! (PixelIsArea, the default) or its centre (PixelIsPoint), the EPSG code, and the linear
//! (ProjLinearUnitsGeoKey) and vertical (VerticalUnitsGeoKey) units, which are converted to
//! metres. GDAL's NoData tag (42113, text) marks missing values.

use std::io::Cursor;

use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

use super::geokeys::geo_info;
use crate::{DemError, MapGrid, Units};

/// Parses the bytes of a GeoTIFF; `source` names the file in errors.
pub fn parse_geotiff(bytes: &[u8], source: &str) -> Result<MapGrid, DemError> {
    let invalid = |what: String| DemError::Invalid {
        file: source.into(),
        what,
    };
    let tiff_err = |e: tiff::TiffError| {
        invalid(format!(
            "not a readable TIFF ({e}); the file may be truncated or damaged: re-export it"
        ))
    };
    // A damaged header must not make the decoder allocate without bound: allow 64× the file's
    // size (DEMs compress a few times, rarely more than 20×), at least 256 MiB.
    let mut limits = Limits::default();
    limits.decoding_buffer_size = bytes.len().saturating_mul(64).max(256 << 20);
    limits.intermediate_buffer_size = limits.decoding_buffer_size;
    let mut dec = Decoder::new(Cursor::new(bytes))
        .map_err(tiff_err)?
        .with_limits(limits);
    let (w, h) = dec.dimensions().map_err(tiff_err)?;
    let (w, h) = (w as usize, h as usize);
    match dec.colortype().map_err(tiff_err)? {
        tiff::ColorType::Gray(_) => {}
        other => {
            return Err(invalid(format!(
                "holds {other:?} samples; runup reads single-band elevation GeoTIFFs: extract \
                 the elevation band (e.g. `gdal_translate -b 1`)"
            )))
        }
    }
    let f64_tag = |dec: &mut Decoder<Cursor<&[u8]>>, tag: Tag, name: &str| {
        dec.find_tag(tag)
            .map_err(tiff_err)?
            .ok_or_else(|| {
                invalid(format!(
                    "no {name} tag: the file is not georeferenced; runup needs ModelPixelScale \
                     and ModelTiepoint (write it with `gdal_translate -of GTiff`)"
                ))
            })?
            .into_f64_vec()
            .map_err(tiff_err)
    };
    let opt_f64 = |dec: &mut Decoder<Cursor<&[u8]>>, tag: Tag| -> Result<_, DemError> {
        match dec.find_tag(tag).map_err(tiff_err)? {
            Some(v) => Ok(Some(v.into_f64_vec().map_err(tiff_err)?)),
            None => Ok(None),
        }
    };
    let transformation = opt_f64(&mut dec, Tag::ModelTransformationTag)?;
    if let Some(m) = &transformation {
        // x = m0·i + m1·j + m3, y = m4·i + m5·j + m7 (pixel corner (i, j)).
        if m.len() < 8 || m[1] != 0.0 || m[4] != 0.0 {
            return Err(invalid(format!(
                "ModelTransformation (tag 34264) {:?} rotates or shears the grid; runup reads \
                 north-up grids only: resample it north up (e.g. `gdalwarp -t_srs` the file's \
                 own CRS)",
                &m[..m.len().min(8)]
            )));
        }
    }
    let (scale, tie) = match (opt_f64(&mut dec, Tag::ModelPixelScaleTag)?, transformation) {
        (None, Some(m)) => (vec![m[0], -m[5]], vec![0.0, 0.0, 0.0, m[3], m[7], 0.0]),
        (scale, _) => (
            match scale {
                Some(s) => s,
                None => f64_tag(&mut dec, Tag::ModelPixelScaleTag, "ModelPixelScale")?,
            },
            f64_tag(&mut dec, Tag::ModelTiepointTag, "ModelTiepoint")?,
        ),
    };
    if scale.len() < 2 || tie.len() < 6 || !(scale[0] > 0.0 && scale[1] > 0.0) {
        return Err(invalid(format!(
            "ModelPixelScale {scale:?} / ModelTiepoint {tie:?} do not give a positive pixel \
             size and a tiepoint; re-export the file"
        )));
    }
    let keys: Vec<u16> = match dec.find_tag(Tag::GeoKeyDirectoryTag).map_err(tiff_err)? {
        Some(v) => v.into_u16_vec().map_err(tiff_err)?,
        None => Vec::new(),
    };
    let doubles = opt_f64(&mut dec, Tag::GeoDoubleParamsTag)?.unwrap_or_default();
    let geo = geo_info(&keys, &doubles).map_err(invalid)?;
    let (crs, pixel_is_point) = (geo.crs, geo.pixel_is_point);
    let nodata: Option<f64> = match dec.find_tag(Tag::GdalNodata).map_err(tiff_err)? {
        Some(v) => {
            let s = v.into_string().map_err(tiff_err)?;
            let s = s.trim_matches(|c: char| c == '\0' || c.is_whitespace());
            Some(s.parse().map_err(|_| {
                invalid(format!(
                    "GDAL_NODATA tag `{s}` is not a number; fix the tag"
                ))
            })?)
        }
        None => None,
    };
    let image = dec.read_image().map_err(tiff_err)?;
    let values: Vec<f64> = match image {
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F64(v) => v,
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        _ => {
            return Err(invalid(
                "samples are 64-bit integers or unsigned 32-bit; convert to float32 (e.g. \
                 `gdal_translate -ot Float32`)"
                    .into(),
            ))
        }
    };
    if values.len() != w * h {
        return Err(invalid(format!(
            "{} samples decoded for a {w} × {h} image; the file is damaged: re-export it",
            values.len()
        )));
    }
    // North row first in the file; south row first in the grid.
    let mut z = Vec::with_capacity(w * h);
    for row in values.chunks_exact(w).rev() {
        z.extend(row.iter().map(|&v| {
            if v.is_nan() || Some(v) == nodata {
                f64::NAN
            } else {
                v
            }
        }));
    }
    let (sx, sy) = (scale[0], scale[1]);
    let shift = if pixel_is_point { 0.0 } else { 0.5 };
    let west = tie[3] + (shift - tie[0]) * sx;
    let north = tie[4] - (shift - tie[1]) * sy;
    let mut grid = MapGrid {
        ncols: w,
        nrows: h,
        dx: sx,
        dy: sy,
        west,
        south: north - (h - 1) as f64 * sy,
        z,
        crs,
        crs_text: None,
        epsg: geo.epsg,
        units: Units::METRES,
    };
    grid.scale_units(geo.units);
    grid.require_data(source)?;
    Ok(grid)
}
