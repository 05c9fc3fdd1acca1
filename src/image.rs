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

    /// Pixels with a NaN or infinite channel, and the first of them (x, y).
    pub fn non_finite_pixels(&self) -> (usize, Option<(u32, u32)>) {
        let w = self.width.max(1) as usize;
        let mut first = None;
        let mut n = 0;
        for (i, p) in self.data.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                n += 1;
                first.get_or_insert(((i % w) as u32, (i / w) as u32));
            }
        }
        (n, first)
    }
}

fn finite(p: &[f32; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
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
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_noise_rmse: Option<f64>,
    /// √max(MSE − mean reference variance, 0): the RMSE against the noise-free image, estimated
    /// (E[(a − R)²] = (a − μ)² + Var R for an independent unbiased reference R).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corrected_rmse: Option<f64>,
    /// Pixels the metrics cover: those finite in both images (and in the variance).
    pub pixels_compared: u64,
    /// Pixels left out because a value of one of the images is NaN or infinite; callers that
    /// do not accept a partial comparison refuse a non-zero count.
    pub pixels_skipped: u64,
}

fn same_size(a: &Image, b: &Image) -> anyhow::Result<()> {
    if a.width != b.width || a.height != b.height {
        anyhow::bail!(
            "image sizes differ: {}×{} against {}×{}; expected equal sizes",
            a.width,
            a.height,
            b.width,
            b.height
        );
    }
    Ok(())
}

/// Compares `a` against the reference `b`; the sizes must agree. Pixels with a NaN or infinite
/// value in either image are left out and counted ([`ErrorMetrics::pixels_skipped`]); an
/// error when no pixel is left.
pub fn compare(a: &Image, b: &Image) -> anyhow::Result<ErrorMetrics> {
    same_size(a, b)?;
    let (mut se, mut rel, mut ref2) = (0.0f64, 0.0f64, 0.0f64);
    let (mut la, mut lb, mut used) = (0.0f64, 0.0f64, 0u64);
    for (p, q) in a.data.iter().zip(&b.data) {
        if !finite(p) || !finite(q) {
            continue;
        }
        used += 1;
        la += lum(p);
        lb += lum(q);
        for c in 0..3 {
            let d = p[c] as f64 - q[c] as f64;
            se += d * d;
            rel += d * d / (q[c] as f64 * q[c] as f64 + 0.01);
            ref2 += q[c] as f64 * q[c] as f64;
        }
    }
    let skipped = a.data.len() as u64 - used;
    if used == 0 && !a.data.is_empty() {
        anyhow::bail!(
            "no pixel is finite in both images ({skipped} pixels hold NaN or infinite values); \
             expected finite images"
        );
    }
    let n = (used * 3).max(1) as f64;
    let (la, lb) = (la / used.max(1) as f64, lb / used.max(1) as f64);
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
        pixels_compared: used,
        pixels_skipped: skipped,
    })
}

/// Refuses a variance image with a negative, NaN or infinite value, naming how many pixels
/// and the first.
pub fn check_variance(variance: &Image) -> anyhow::Result<()> {
    let w = variance.width.max(1) as usize;
    let bad = |v: &f32| !(v.is_finite() && *v >= 0.0);
    let n = variance.data.iter().filter(|p| p.iter().any(bad)).count();
    if let Some(i) = variance.data.iter().position(|p| p.iter().any(bad)) {
        anyhow::bail!(
            "the variance image holds {n} pixel(s) with a negative, NaN or infinite value (the \
             first at x {}, y {}: {:?}); expected finite values ≥ 0",
            i % w,
            i / w,
            variance.data[i]
        );
    }
    Ok(())
}

/// [`compare`], plus the metrics that remove the reference's noise, given the variance of each
/// reference pixel's mean (`reference::render_with_variance`); the three sizes must agree and
/// the variance must be finite and ≥ 0 ([`check_variance`]).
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
    check_variance(variance)?;
    let mut m = compare(a, b)?;
    let v: f64 = a
        .data
        .iter()
        .zip(&b.data)
        .zip(&variance.data)
        .filter(|((p, q), _)| finite(p) && finite(q))
        .flat_map(|(_, s)| s.iter().map(|&x| x as f64))
        .sum::<f64>()
        / (m.pixels_compared * 3).max(1) as f64;
    m.reference_noise_rmse = Some(v.sqrt());
    m.corrected_rmse = Some((m.rmse * m.rmse - v).max(0.0).sqrt());
    Ok(m)
}

/// Per-pixel squared error of `a` against `b` (summed over channels), and the share of the total
/// squared error held by the worst `fraction` of the compared pixels: where an RMSE comes from.
/// Pixels with a NaN or infinite value in either image are NaN in the map and left out of the
/// share.
pub fn error_map(a: &Image, b: &Image, fraction: f64) -> anyhow::Result<(Image, f64)> {
    same_size(a, b)?;
    let se: Vec<Option<f64>> = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(p, q)| {
            (finite(p) && finite(q))
                .then(|| (0..3).map(|c| (p[c] as f64 - q[c] as f64).powi(2)).sum())
        })
        .collect();
    let mut map = Image::black(a.width, a.height);
    for (m, e) in map.data.iter_mut().zip(&se) {
        *m = [e.map_or(f32::NAN, |e| e as f32); 3];
    }
    let mut sorted: Vec<f64> = se.into_iter().flatten().collect();
    let total: f64 = sorted.iter().sum();
    sorted.sort_by(|x, y| y.total_cmp(x));
    let k = ((sorted.len() as f64 * fraction).ceil() as usize).min(sorted.len());
    let share = if total > 0.0 {
        sorted[..k].iter().sum::<f64>() / total
    } else {
        0.0
    };
    Ok((map, share))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(v: &[[f32; 3]]) -> Image {
        Image {
            width: v.len() as u32,
            height: 1,
            data: v.to_vec(),
        }
    }

    #[test]
    fn non_finite_pixels_are_counted_and_left_out() {
        let b = img(&[[1.0; 3], [2.0; 3], [3.0; 3], [4.0; 3]]);
        let mut a = b.clone();
        a.data[1] = [f32::NAN, 0.0, 0.0];
        a.data[3] = [0.0, f32::INFINITY, 0.0];
        assert_eq!(a.non_finite_pixels(), (2, Some((1, 0))));
        let m = compare(&a, &b).unwrap();
        assert_eq!((m.pixels_compared, m.pixels_skipped), (2, 2));
        assert_eq!(m.rmse, 0.0, "the finite pixels agree");
        assert!(m.mean_relative_luminance_difference == 0.0 && m.relative_mse == 0.0);
        let (map, share) = error_map(&a, &b, 0.5).unwrap();
        assert!(map.data[1][0].is_nan() && map.data[0][0] == 0.0);
        assert_eq!(share, 0.0);
        // A reference with NaN is left out the same way.
        let m = compare(&b, &a).unwrap();
        assert_eq!(m.pixels_skipped, 2);
        let all_bad = img(&[[f32::NAN; 3]; 4]);
        let e = compare(&all_bad, &b).unwrap_err().to_string();
        assert!(e.contains("no pixel is finite"), "{e}");
    }

    #[test]
    fn bad_variances_are_refused() {
        let b = img(&[[1.0; 3], [2.0; 3]]);
        for bad in [-0.5, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let v = img(&[[0.0; 3], [0.1, bad, 0.0]]);
            let e = compare_with_variance(&b, &b, &v).unwrap_err().to_string();
            assert!(
                e.contains("1 pixel(s)") && e.contains("x 1, y 0") && e.contains("≥ 0"),
                "{bad}: {e}"
            );
        }
        let v = img(&[[0.01; 3], [0.0; 3]]);
        let m = compare_with_variance(&b, &b, &v).unwrap();
        // 0.01 is rounded to f32 (relative error 2e-8): a relative tolerance of 1e-6.
        let want = 0.005f64.sqrt();
        assert!((m.reference_noise_rmse.unwrap() - want).abs() < 1e-6 * want);
    }
}
