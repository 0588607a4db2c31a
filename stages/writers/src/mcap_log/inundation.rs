//! The inundation maps as one `foxglove.Grid` on `/inundation`.

use super::channel::Channel;
use super::scene::timestamp;
use super::*;
use crate::WriteError;
use foxglove::bytes::{BufMut, BytesMut};
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{Grid, PackedElementField, Pose, Quaternion, Vector2, Vector3};
use foxglove::Encode;
use runup_state::InundationMaps;

impl McapLog {
    /// Writes the inundation maps to [`TOPIC_INUNDATION`] as a `foxglove.Grid` (float32
    /// layers [`INUNDATION_FIELDS`], NaN where not land or never wet) in the local frame, its
    /// corner at the grid's lower-left corner, at the maps' `sim_time`.
    pub fn write_inundation(&mut self, m: &InundationMaps) -> Result<(), WriteError> {
        let path = self.path.clone();
        let mcap_err = |source| WriteError::Mcap {
            path: path.clone(),
            source,
        };
        if self.inundation.is_none() {
            let schema = Grid::get_schema().expect("foxglove.Grid has a protobuf schema");
            let writer = self
                .writer
                .as_mut()
                .ok_or_else(|| WriteError::Finished { path: path.clone() })?;
            let id = writer
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .map_err(mcap_err)?;
            let encoding = Grid::get_message_encoding();
            self.inundation =
                Some(Channel::add(writer, id, TOPIC_INUNDATION, &encoding).map_err(mcap_err)?);
        }
        let g = &m.grid;
        let n = g.len();
        let stride = 4 * INUNDATION_FIELDS.len();
        let mut data = BytesMut::with_capacity(n * stride);
        for k in 0..n {
            for v in [
                m.max_depth[k],
                m.max_speed[k],
                m.arrival[k],
                m.time_wet[k],
                m.ground[k],
            ] {
                data.put_f32_le(v as f32);
            }
        }
        let (cx, cy) = g.corner();
        let grid = Grid {
            timestamp: Some(timestamp(sim_time_nanos(m.sim_time))),
            frame_id: FRAME_ID.to_string(),
            pose: Some(Pose {
                position: Some(Vector3 {
                    x: cx,
                    y: cy,
                    z: 0.0,
                }),
                orientation: Some(Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                }),
            }),
            column_count: g.ncols as u32,
            cell_size: Some(Vector2 {
                x: g.cell,
                y: g.cell,
            }),
            row_stride: (stride * g.ncols) as u32,
            cell_stride: stride as u32,
            fields: INUNDATION_FIELDS
                .iter()
                .enumerate()
                .map(|(i, name)| PackedElementField {
                    name: name.to_string(),
                    offset: (4 * i) as u32,
                    r#type: NumericType::Float32 as i32,
                })
                .collect(),
            data: data.freeze(),
        };
        self.encoded.clear();
        grid.encode(&mut self.encoded)
            .map_err(|source| WriteError::Protobuf {
                path: self.path.clone(),
                source,
            })?;
        let mut channel = self.inundation.expect("registered above");
        let header = channel.next_header(m.sim_time);
        self.inundation = Some(channel);
        self.write_message(&header)
    }
}
