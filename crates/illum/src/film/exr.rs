//! OpenEXR output: float images, one layer per pass.

use super::Film;
use exr::prelude::*;

/// Encode named films (all the same size) as the layers of one 32-bit float OpenEXR image,
/// each with R, G, B channels, losslessly compressed.
///
/// # Errors
/// If the films differ in size or the encoder fails.
pub fn encode_exr(layers: &[(&str, &Film)]) -> std::result::Result<Vec<u8>, String> {
    let Some((_, first)) = layers.first() else {
        return Err("no layers to write".into());
    };
    let size = (first.width as usize, first.height as usize);
    let mut out = Vec::with_capacity(layers.len());
    for (name, film) in layers {
        if (film.width as usize, film.height as usize) != size {
            return Err(format!(
                "layer {name} is {}×{}, not {}×{}",
                film.width, film.height, size.0, size.1
            ));
        }
        let channel = |c: usize, n: &str| {
            let samples: Vec<f32> = film.pixels.iter().map(|p| p.to_array()[c]).collect();
            AnyChannel::new(n, FlatSamples::F32(samples))
        };
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> =
            [channel(0, "R"), channel(1, "G"), channel(2, "B")]
                .into_iter()
                .collect();
        let channels = AnyChannels::sort(list);
        out.push(Layer::new(
            size,
            LayerAttributes::named(*name),
            Encoding::FAST_LOSSLESS,
            channels,
        ));
    }
    let image = Image::from_layers(
        ImageAttributes::new(IntegerBounds::from_dimensions(size)),
        out,
    );
    let mut bytes = std::io::Cursor::new(Vec::new());
    image
        .write()
        .non_parallel()
        .to_buffered(&mut bytes)
        .map_err(|e| format!("EXR encoding failed: {e}"))?;
    Ok(bytes.into_inner())
}
