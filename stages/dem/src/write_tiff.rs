//! Writing GeoTIFFs: a [`MapRaster`] as one float32 band with its georeference and GeoKeys.

use std::io::{self, Seek, Write};

use tiff::encoder::{colortype::Gray32Float, TiffEncoder};
use tiff::tags::Tag;

use crate::units::{FOOT, US_SURVEY_FOOT};
use crate::{Crs, MapCrs, MapRaster, NODATA};

/// GeoAsciiParamsTag.
const GEO_ASCII_PARAMS: u16 = 34737;
/// GeoDoubleParamsTag.
const GEO_DOUBLE_PARAMS: u16 = 34736;
/// "User-defined" in a GeoKey.
const USER_DEFINED: u16 = 32767;

/// Writes `raster` as a GeoTIFF: one float32 band, north row first, uncompressed, with
/// ModelPixelScale (33550: the cell), ModelTiepoint (33922: the north-west corner, PixelIsArea),
/// GDAL_NODATA (42113: `-9999`, written for NaN cells) and a GeoKey directory (34735) built
/// from `crs`:
///
/// - GTModelTypeGeoKey 2 (geographic) or 1 (projected) and GTRasterTypeGeoKey 1 (PixelIsArea);
/// - geographic: GeographicTypeGeoKey = the EPSG code (4326 when the DEM named no system:
///   runup's projection assumes WGS84) and GeogAngularUnitsGeoKey 9102 (degree);
/// - projected with an EPSG code: ProjectedCSTypeGeoKey = the code, and ProjLinearUnitsGeoKey
///   (9001 metre, 9002 foot, 9003 US survey foot, or 32767 with ProjLinearUnitSizeGeoKey);
/// - a system known only from a WKT `.prj` (no EPSG code): GTModelTypeGeoKey 32767
///   (user-defined) and PCSCitationGeoKey = `ESRI PE String = <WKT>`, which GDAL (and ArcGIS)
///   read as the system's definition; runup does not turn WKT into GeoKey projection
///   parameters itself, so other readers may see only the citation. A key-value `.prj`
///   without a code (other than WGS84 UTM) is written beside the grids but not into the GeoTIFF;
/// - no system at all (a DEM made in code, or a projected file without `.prj`): only the raster
///   type, so GIS tools report no coordinate system rather than a wrong one.
pub fn write_geotiff(
    raster: &MapRaster,
    crs: &MapCrs,
    out: &mut (impl Write + Seek),
) -> io::Result<()> {
    let tiff_err = |e: tiff::TiffError| io::Error::other(e.to_string());
    let (w, h) = (raster.ncols, raster.nrows);
    let too_big = |n: usize| u32::try_from(n).map_err(|_| io::Error::other("raster too large"));
    let (w32, h32) = (too_big(w)?, too_big(h)?);
    let mut samples = Vec::with_capacity(w * h);
    if w > 0 {
        for row in raster.values.chunks(w).rev() {
            samples.extend(
                row.iter()
                    .map(|&v| if v.is_nan() { NODATA as f32 } else { v as f32 }),
            );
        }
    }
    let keys = GeoKeys::of(crs);
    let mut enc = TiffEncoder::new(out).map_err(tiff_err)?;
    let mut image = enc.new_image::<Gray32Float>(w32, h32).map_err(tiff_err)?;
    let north = raster.corner.1 + h as f64 * raster.cell;
    let d = image.encoder();
    d.write_tag(
        Tag::ModelPixelScaleTag,
        &[raster.cell, raster.cell, 0.0][..],
    )
    .map_err(tiff_err)?;
    d.write_tag(
        Tag::ModelTiepointTag,
        &[0.0, 0.0, 0.0, raster.corner.0, north, 0.0][..],
    )
    .map_err(tiff_err)?;
    d.write_tag(Tag::GeoKeyDirectoryTag, &keys.directory()[..])
        .map_err(tiff_err)?;
    if !keys.doubles.is_empty() {
        d.write_tag(Tag::GeoDoubleParamsTag, &keys.doubles[..])
            .map_err(tiff_err)?;
    }
    if !keys.ascii.is_empty() {
        d.write_tag(Tag::GeoAsciiParamsTag, keys.ascii.as_str())
            .map_err(tiff_err)?;
    }
    d.write_tag(Tag::GdalNodata, format!("{NODATA}").as_str())
        .map_err(tiff_err)?;
    image.write_data(&samples).map_err(tiff_err)?;
    Ok(())
}

/// GeoKeys being built: `(id, location, count, value)` entries and the parameter tags.
#[derive(Default)]
struct GeoKeys {
    keys: Vec<[u16; 4]>,
    doubles: Vec<f64>,
    ascii: String,
}

impl GeoKeys {
    fn of(crs: &MapCrs) -> GeoKeys {
        let mut k = GeoKeys::default();
        // A WKT `.prj` without an EPSG code travels as GDAL's "ESRI PE String" citation under
        // a user-defined model type (GDAL reads at most 2400 bytes of it).
        let wkt = crs.prj.as_deref().map(str::trim).filter(|p| {
            p.ends_with(']') && crs.epsg.is_none() && p.len() < 2300 && crs.kind.is_some()
        });
        if let Some(w) = wkt {
            k.short(1024, USER_DEFINED);
            k.short(1025, 1);
            k.citation(3073, w);
        } else {
            match crs.kind {
                Some(Crs::Geographic) => {
                    k.short(1024, 2);
                    k.short(1025, 1);
                    k.short(2048, crs.epsg.unwrap_or(4326));
                    k.short(2054, 9102);
                }
                Some(Crs::Projected) if crs.epsg.is_some() => {
                    k.short(1024, 1);
                    k.short(1025, 1);
                    k.short(3072, crs.epsg.unwrap_or(USER_DEFINED));
                    let f = crs.units.linear;
                    match [(1.0, 9001), (FOOT, 9002), (US_SURVEY_FOOT, 9003)]
                        .iter()
                        .find(|(u, _)| (f / u - 1.0).abs() < 1e-9)
                    {
                        Some(&(_, code)) => k.short(3076, code),
                        None => {
                            k.short(3076, USER_DEFINED);
                            k.keys
                                .push([3077, GEO_DOUBLE_PARAMS, 1, k.doubles.len() as u16]);
                            k.doubles.push(f);
                        }
                    }
                }
                _ => k.short(1025, 1),
            }
        }
        k.keys.sort_by_key(|e| e[0]);
        k
    }

    fn short(&mut self, id: u16, value: u16) {
        self.keys.push([id, 0, 1, value]);
    }

    /// Citation key `id` (PCSCitationGeoKey, 3073) = `ESRI PE String = <wkt>` in
    /// GeoAsciiParams (`|`-terminated).
    fn citation(&mut self, id: u16, wkt: &str) {
        let text: String = format!("ESRI PE String = {}", wkt.trim())
            .chars()
            .map(|c| {
                if c.is_ascii() && c != '|' && c != '\0' && c >= ' ' {
                    c
                } else {
                    ' '
                }
            })
            .collect();
        let offset = self.ascii.len() as u16;
        self.keys
            .push([id, GEO_ASCII_PARAMS, text.len() as u16 + 1, offset]);
        self.ascii.push_str(&text);
        self.ascii.push('|');
    }

    fn directory(&self) -> Vec<u16> {
        let mut v = vec![1, 1, 0, self.keys.len() as u16];
        v.extend(self.keys.iter().flatten());
        v
    }
}
