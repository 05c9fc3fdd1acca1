//! Images: linear radiance buffers, PNG (tonemapped sRGB) and EXR (linear) output, and the
//! error metrics used to compare renders.

use anyhow::Context;
use std::path::Path;

/// A linear-radiance image, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Radiance per pixel (rgb).
    pub data: Vec<[f32; 3]>,
}

fn srgb(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

impl Image {
    /// A black image.
    pub fn black(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            data: vec![[0.0; 3]; (width * height) as usize],
        }
    }

    /// Writes a tonemapped (clamped, sRGB-encoded) PNG.
    pub fn write_png(&self, path: &Path) -> anyhow::Result<()> {
        let bytes: Vec<u8> = self.data.iter().flat_map(|p| p.map(srgb)).collect();
        image::save_buffer(
            path,
            &bytes,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
        )
        .with_context(|| format!("{}: cannot write PNG", path.display()))
    }

    /// Writes linear radiance as an OpenEXR file.
    pub fn write_exr(&self, path: &Path) -> anyhow::Result<()> {
        let w = self.width as usize;
        exr::prelude::write_rgb_file(path, w, self.height as usize, |x, y| {
            let p = self.data[y * w + x];
            (p[0], p[1], p[2])
        })
        .with_context(|| format!("{}: cannot write EXR", path.display()))
    }

    /// Reads the first RGB(A) layer of an OpenEXR file.
    pub fn read_exr(path: &Path) -> anyhow::Result<Image> {
        use exr::prelude::*;
        let img = read_first_rgba_layer_from_file(
            path,
            |res, _| (res.width(), vec![[0f32; 3]; res.width() * res.height()]),
            |(w, px): &mut (usize, Vec<[f32; 3]>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * *w + pos.x()] = [r, g, b]
            },
        )
        .with_context(|| {
            format!(
                "{}: cannot read EXR (expected an OpenEXR image with RGB channels)",
                path.display()
            )
        })?;
        let size = img.layer_data.size;
        Ok(self::Image {
            width: size.width() as u32,
            height: size.height() as u32,
            data: img.layer_data.channel_data.pixels.1,
        })
    }

    /// Mean Rec. 709 luminance.
    pub fn mean_luminance(&self) -> f64 {
        self.data.iter().map(lum).sum::<f64>() / self.data.len().max(1) as f64
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.data.iter().all(|p| p.iter().all(|v| v.is_finite()))
    }
}

fn lum(p: &[f32; 3]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

/// Differences between an image and a reference.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ErrorMetrics {
    /// Root-mean-square error over all pixels and channels.
    pub rmse: f64,
    /// Relative MSE: mean of (a − b)² / (b² + 0.01) over pixels and channels.
    pub relative_mse: f64,
    /// |mean luminance(a) − mean luminance(b)| / mean luminance(b).
    pub mean_relative_luminance_difference: f64,
    /// RMSE divided by the reference's RMS value.
    pub relative_rmse: f64,
    /// √(mean variance of the reference's pixels): the RMSE a perfect image would show against
    /// this reference (with [`compare_with_variance`]).
    pub reference_noise_rmse: Option<f64>,
    /// √max(MSE − mean reference variance, 0): the RMSE against the noise-free image, estimated
    /// (E[(a − R)²] = (a − μ)² + Var R for an independent unbiased reference R).
    pub corrected_rmse: Option<f64>,
}

/// Compares `a` against the reference `b`; the sizes must agree.
pub fn compare(a: &Image, b: &Image) -> anyhow::Result<ErrorMetrics> {
    if a.width != b.width || a.height != b.height {
        anyhow::bail!(
            "image sizes differ: {}×{} against {}×{}; expected equal sizes",
            a.width,
            a.height,
            b.width,
            b.height
        );
    }
    let (mut se, mut rel, mut ref2) = (0.0f64, 0.0f64, 0.0f64);
    for (p, q) in a.data.iter().zip(&b.data) {
        for c in 0..3 {
            let d = p[c] as f64 - q[c] as f64;
            se += d * d;
            rel += d * d / (q[c] as f64 * q[c] as f64 + 0.01);
            ref2 += q[c] as f64 * q[c] as f64;
        }
    }
    let n = (a.data.len() * 3).max(1) as f64;
    let (la, lb) = (a.mean_luminance(), b.mean_luminance());
    Ok(ErrorMetrics {
        rmse: (se / n).sqrt(),
        relative_mse: rel / n,
        mean_relative_luminance_difference: if lb > 0.0 {
            (la - lb).abs() / lb
        } else {
            (la - lb).abs()
        },
        relative_rmse: if ref2 > 0.0 {
            (se / ref2).sqrt()
        } else {
            (se / n).sqrt()
        },
        reference_noise_rmse: None,
        corrected_rmse: None,
    })
}

/// [`compare`], plus the metrics that remove the reference's noise, given the variance of each
/// reference pixel's mean (`reference::render_with_variance`); the three sizes must agree.
pub fn compare_with_variance(
    a: &Image,
    b: &Image,
    variance: &Image,
) -> anyhow::Result<ErrorMetrics> {
    if variance.width != b.width || variance.height != b.height {
        anyhow::bail!(
            "the variance image is {}×{}, the reference {}×{}; expected equal sizes",
            variance.width,
            variance.height,
            b.width,
            b.height
        );
    }
    let mut m = compare(a, b)?;
    let n = (b.data.len() * 3).max(1) as f64;
    let v: f64 = variance
        .data
        .iter()
        .flat_map(|p| p.iter().map(|&x| x as f64))
        .sum::<f64>()
        / n;
    m.reference_noise_rmse = Some(v.sqrt());
    m.corrected_rmse = Some((m.rmse * m.rmse - v).max(0.0).sqrt());
    Ok(m)
}

/// Per-pixel squared error of `a` against `b` (summed over channels), and the share of the total
/// squared error held by the worst `fraction` of pixels: where an RMSE comes from.
pub fn error_map(a: &Image, b: &Image, fraction: f64) -> anyhow::Result<(Image, f64)> {
    if a.width != b.width || a.height != b.height {
        anyhow::bail!(
            "image sizes differ: {}×{} against {}×{}; expected equal sizes",
            a.width,
            a.height,
            b.width,
            b.height
        );
    }
    let se: Vec<f64> = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(p, q)| (0..3).map(|c| (p[c] as f64 - q[c] as f64).powi(2)).sum())
        .collect();
    let mut map = Image::black(a.width, a.height);
    for (m, &e) in map.data.iter_mut().zip(&se) {
        *m = [e as f32; 3];
    }
    let total: f64 = se.iter().sum();
    let mut sorted = se;
    sorted.sort_by(|x, y| y.total_cmp(x));
    let k = ((sorted.len() as f64 * fraction).ceil() as usize).min(sorted.len());
    let share = if total > 0.0 {
        sorted[..k].iter().sum::<f64>() / total
    } else {
        0.0
    };
    Ok((map, share))
}
