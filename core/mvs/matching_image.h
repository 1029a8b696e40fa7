#pragma once
// The grey image that every dense decision is made on, and how much of it is noise.
// A dim room, a dark object or a short exposure scales a photo's grey levels; a high ISO adds
// grain. Neither should change which surfaces are matched, so the matching image is stretched to
// the photo's own range (the same for any gain), and thresholds that tell texture from noise are
// taken relative to the noise measured in the photo, not to 0..255. The colours written to clouds
// and textures are always the photo's own; this image is for decisions only.
#include <opencv2/core.hpp>

namespace parallax {

struct MatchingImage {
  cv::Mat grey;       // CV_32F, the 99.5th percentile of the photo's luminance at 1
  float noise = 0;    // standard deviation of the noise, in the units of grey (0: not measured)
  float level = 0;    // one grey level of the photo, in the units of grey (its quantisation step)
};

// The luminance of a photo (an 8-bit grey, BGR or BGRA photo, or its luminance in grey levels as
// CV_32F: readLuminance), stretched so that its 99.5th percentile maps to 1 whatever the exposure; a photo darker than a few grey levels everywhere stays as dark as it
// is (there is nothing to stretch). `smoothing` is the standard deviation (pixels) of a Gaussian
// applied after the stretch: a matcher that samples its window every few pixels sees the texture
// between its samples instead of aliasing it, and a dark photo's few grey levels are averaged into
// finer ones. With noise_spacing > 0 the noise is measured on the result between pixels that far
// apart, the spacing at which the matcher samples it (see estimateNoise); 0 leaves it unmeasured
// (the source views' noise is never asked for).
MatchingImage matchingImage(const cv::Mat& photo, float smoothing = 0.0f, int noise_spacing = 0);

// Standard deviation of the noise of a grey image (CV_32F) as seen by samples `spacing` pixels apart
// (a smoothed image's noise is correlated between neighbours, less so further apart), robust to
// texture: the median absolute response to a 3x3 mask that cancels any plane (Immerkaer 1996) with
// its taps `spacing` apart, over the pixels whose neighbourhood is neither clipped at black nor
// saturated, where noise would be cut off.
float estimateNoise(const cv::Mat& grey, float level, int spacing = 1);

}  // namespace parallax
