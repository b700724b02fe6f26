//! Which kernel of `shaders/resample_image.wgsl` a pass runs, as a typed
//! value that yields its entry point and its pipeline constants: the one
//! place where modes and policies become the shader's numbers.

use super::tables::MAX_SPAN;
use super::Conv;
use crate::fused::SEGMENT_ROWS;
use crate::pixel::Layout;
use crate::plan::TapGuard;
use crate::shaders::resample_image::Overrides;
use crate::weights::EdgeMode;

/// A block kernel's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct BlockShape {
    /// `BLOCK_SPAN`: the largest span of the table's blocks.
    pub span: u32,
    /// `REPEAT`: rows or columns an invocation runs with one block.
    pub repeat: u32,
    /// `(REACH_LO, REACH_HI)`: the block pixels each of the four outputs
    /// weighs ([`block_reach`](super::tables::block_reach)).
    pub reach: (u32, u32),
}

/// The kernel family of a pass, with what only that family specialises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Kernel {
    /// One output per invocation (`pass_h`, `pass_v`): any table, and the
    /// only kernels that honour NaN and infinity.
    PerOutput {
        /// Along the vertical axis.
        vertical: bool,
    },
    /// Blocks of four outputs sharing their loads (`pass_h4`, `pass_v4`).
    Blocks {
        /// Along the vertical axis.
        vertical: bool,
        /// The table's blocks.
        shape: BlockShape,
        /// `WHOLE_BLOCKS`: every block lies inside its row (horizontal).
        whole_blocks: bool,
    },
    /// Working values to stored ones (`pass_pack`), after a last pass
    /// whose kernel stores single pixels.
    Pack,
    /// Both axes in one dispatch (`pass_hv`), no intermediate image.
    Fused {
        /// The horizontal table's blocks.
        shape: BlockShape,
        /// `SLOTS`: outputs in flight.
        slots: u32,
        /// `ONE_FINISH`: at most one output row finishes per step.
        one_finish: bool,
        /// `ROW_SYNC`: a workgroup barrier opens each step.
        row_sync: bool,
        /// `WHOLE_BLOCKS`, as for [`Kernel::Blocks`].
        whole_blocks: bool,
    },
}

/// A pipeline: the kernel and what every kernel specialises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct Key {
    pub kernel: Kernel,
    pub edge: EdgeMode,
    pub nonfinite: TapGuard,
    /// The source holds a stored image's bytes in this layout
    /// (`SRC_CHANNELS`, `SRC_BYTES`); `None` reads working values.
    pub src: Option<Layout>,
    /// The source is the previous pass's buffer (`SRC_BUF`).
    pub src_buf: bool,
    /// The output is stored in this layout (`DST_CHANNELS`, `DST_BYTES`);
    /// `None` writes working values.
    pub dst: Option<Layout>,
    /// The conversions at the stored ends, default where neither is.
    pub conv: Conv,
    /// Sums as differences from a reference pixel (`REFERENCE`): where
    /// the tables the kernel reads sum to 1.
    pub reference: bool,
}

impl Key {
    /// The entry point in `resample_image.wgsl`.
    pub fn entry_point(&self) -> &'static str {
        match self.kernel {
            Kernel::PerOutput { vertical: false } => "pass_h",
            Kernel::PerOutput { vertical: true } => "pass_v",
            Kernel::Blocks { vertical: false, .. } => "pass_h4",
            Kernel::Blocks { vertical: true, .. } => "pass_v4",
            Kernel::Pack => "pass_pack",
            Kernel::Fused { .. } => "pass_hv",
        }
    }

    /// The shader's overrides for this pipeline.
    pub fn overrides(&self) -> Overrides {
        let channels = |l: Option<Layout>| l.map_or(0, |l| l.channels.count() as u32);
        let bytes = |l: Option<Layout>| l.map_or(1, |l| l.depth.bytes() as u32);
        let c = self.conv;
        let mut o = Overrides {
            edge: self.edge.shader_code(),
            nonfinite: self.nonfinite.shader_code(),
            src_channels: channels(self.src),
            src_bytes: bytes(self.src),
            dst_channels: channels(self.dst),
            dst_bytes: bytes(self.dst),
            grey: c.grey,
            decode: c.decode,
            premultiply: c.premultiply,
            encode: c.encode,
            linearise: c.linearise,
            unpremultiply: c.unpremultiply,
            src_buf: self.src_buf,
            reference: self.reference,
            ..Overrides::default()
        };
        let mut block = |shape: BlockShape, whole: bool| {
            debug_assert!(shape.span as usize <= MAX_SPAN);
            (o.block_span, o.repeat, o.reach_lo, o.reach_hi) = (shape.span, shape.repeat, shape.reach.0, shape.reach.1);
            o.whole_blocks = whole;
        };
        match self.kernel {
            Kernel::PerOutput { .. } | Kernel::Pack => {}
            Kernel::Blocks { shape, whole_blocks, .. } => block(shape, whole_blocks),
            Kernel::Fused { shape, slots, one_finish, row_sync, whole_blocks } => {
                block(shape, whole_blocks);
                (o.slots, o.segment, o.row_sync, o.one_finish) = (slots, SEGMENT_ROWS as u32, row_sync, one_finish);
            }
        }
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kernel_names_an_entry_point_and_only_overrides_of_the_shader() {
        let info = crate::shaders::find("resample_image").expect("in the table");
        let shape = BlockShape { span: 8, repeat: 8, reach: super::super::tables::FULL_REACH };
        let kernels = [
            Kernel::PerOutput { vertical: false },
            Kernel::PerOutput { vertical: true },
            Kernel::Blocks { vertical: false, shape, whole_blocks: true },
            Kernel::Blocks { vertical: true, shape, whole_blocks: false },
            Kernel::Fused { shape, slots: 5, one_finish: true, row_sync: true, whole_blocks: true },
            Kernel::Pack,
        ];
        let rgb16 = Layout { channels: crate::pixel::Channels::Rgb, depth: crate::pixel::Depth::U16 };
        for kernel in kernels {
            let key = Key {
                kernel,
                edge: EdgeMode::Wrap,
                nonfinite: TapGuard::Unneeded,
                src: Some(Layout::RGBA8),
                src_buf: false,
                dst: Some(rgb16),
                conv: Conv {
                    grey: true,
                    decode: true,
                    premultiply: true,
                    encode: true,
                    linearise: true,
                    unpremultiply: true,
                },
                reference: true,
            };
            assert!(info.entry_points.iter().any(|e| e.name == key.entry_point()), "{kernel:?}");
            let set: Vec<(String, f64)> = key.overrides().constants().map(|(n, v)| (n.to_string(), v)).into();
            info.check_overrides(&set).unwrap_or_else(|e| panic!("{kernel:?}: {e}"));
        }
    }
    #[test]
    fn the_fused_schedule_fits_the_shaders_overrides() {
        // The shader holds SLOTS accumulators (16 fields) and reads
        // segments SEGMENT rows long: the host schedule must agree.
        let info = crate::shaders::find("resample_image").expect("in the table");
        let ov = |name: &str| info.overrides.iter().find(|o| o.name == name).expect(name);
        assert_eq!(ov("SLOTS").max as usize, crate::fused::MAX_SLOTS);
        assert_eq!(ov("SEGMENT").default as usize, super::SEGMENT_ROWS);
        let slot = |l: &&str| {
            let t = l.trim();
            t.strip_prefix('s').and_then(|t| t.strip_suffix(": Acc,")).is_some_and(|n| n.parse::<u32>().is_ok())
        };
        let fields = info.source.lines().filter(slot).count();
        assert_eq!(fields, crate::fused::MAX_SLOTS, "Slots fields in the shader");
    }
}
