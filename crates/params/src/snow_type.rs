//! The kind of snow on the surface, after the seed's 新雪 / ざらめ雪 looks: it sets the
//! ice grains' size and sparkle (texture crate) and is the `render.snow_type` key.

use serde::{Deserialize, Serialize};

/// Kind of snow, after the seed's 新雪 / ざらめ雪 looks; sets the grains' look.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SnowType {
    /// New snow (新雪): fine grains, few small sparkles.
    #[default]
    New,
    /// Compacted snow (しまり雪): rounded grains, more sparkles.
    Compacted,
    /// Granular (corn) snow (ざらめ雪), after melt: large rounded grains, many large sparkles.
    Granular,
}
