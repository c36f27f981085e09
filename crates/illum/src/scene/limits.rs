//! The limits a scene's text and its raw tables are held to ([`Limits`]): checked before
//! anything is built, so a scene over them costs no more than its parse. The limits themselves
//! live in [`crate::limits`], which depends on nothing.

use super::SceneError;
use crate::Limits;

/// The scene-wide limits that the raw file already shows: image size, samples, the number of
/// lights and objects, and the recursion depth. Run before anything is built, so a scene over
/// the limits costs no more than its parse.
pub(crate) fn check_raw_scene(
    limits: &Limits,
    file: &str,
    text: &std::sync::Arc<str>,
    raw: &super::raw::RawScene,
) -> Result<(), SceneError> {
    let over = |span: std::ops::Range<usize>, message: String| {
        Err(SceneError::at(file, text, span, message))
    };
    let which = limits.which();
    if let Some(image) = &raw.image {
        let image = image.get_ref();
        for (value, key) in [
            (&image.width, "image.width"),
            (&image.height, "image.height"),
        ] {
            if let Some(v) = value {
                let x = *v.get_ref();
                if x > i64::from(limits.max_image_side) {
                    return over(
                        v.span(),
                        format!(
                            "`{key}` is {x}: expected at most {} pixels {which}",
                            limits.max_image_side
                        ),
                    );
                }
            }
        }
        if let Some(v) = &image.samples {
            let x = *v.get_ref();
            if x > i64::from(limits.max_samples) {
                return over(
                    v.span(),
                    format!(
                        "`image.samples` is {x}: expected at most {} ({0} × {0} rays per pixel) {which}",
                        limits.max_samples
                    ),
                );
            }
        }
    }
    if let Some(shading) = &raw.shading {
        if let Some(v) = &shading.get_ref().max_depth {
            let x = *v.get_ref();
            if x > i64::from(limits.max_depth) {
                return over(
                    v.span(),
                    format!(
                        "`shading.max_depth` is {x}: expected at most {} bounces {which}",
                        limits.max_depth
                    ),
                );
            }
        }
    }
    if let Some(extra) = raw.light.get(limits.max_lights) {
        return over(
            extra.span(),
            format!(
                "`light[{}]`: the scene has {} lights, expected at most {} {which}",
                limits.max_lights,
                raw.light.len(),
                limits.max_lights
            ),
        );
    }
    if let Some(extra) = raw.object.get(limits.max_objects) {
        return over(
            extra.span(),
            format!(
                "`object[{}]`: the scene has {} objects, expected at most {} {which}",
                limits.max_objects,
                raw.object.len(),
                limits.max_objects
            ),
        );
    }
    Ok(())
}

/// The size of scene text handed over directly (not read from a file).
pub(crate) fn check_scene_text(limits: &Limits, file: &str, text: &str) -> Result<(), SceneError> {
    let len = text.len() as u64;
    if len > limits.max_scene_bytes {
        // Only the start of the text goes into the error, for the pointer.
        let mut cut = text.len().min(200);
        while !text.is_char_boundary(cut) {
            cut -= 1;
        }
        let head = text[..cut].lines().next().unwrap_or("");
        return Err(SceneError::at(
            file,
            &std::sync::Arc::from(head),
            0..0,
            format!(
                "the scene is {}, more than the {} allowed for a scene {}",
                crate::limits::human_bytes(len),
                crate::limits::human_bytes(limits.max_scene_bytes),
                limits.which()
            ),
        ));
    }
    Ok(())
}
