# egotrack configuration. Every key is optional: a key left out keeps its default.
# Use it with 'egotrack track INPUT --config FILE'; check it with 'egotrack config --check FILE'.

# Ego-motion estimation: correspondences and the warp fitted to them.
ego:
  # Ego-motion estimator: Jung & Sukhatme's two-pass least squares, the three-best-match affine, OpenCV's RANSAC, Thoduka et al.'s Fourier-Mellin or Jung et al.'s epipolar split (docs/methods.md). One of: two-pass, three-best, ransac, fourier-mellin, epipolar.
  kind: two-pass
  # Warp model (affine, bilinear, pseudo-perspective: Jung & Sukhatme's Eq. 1-3). One of: affine, bilinear, pseudo-perspective, homography, similarity.
  model: affine
  # Correspondence extraction (KLT tracking or descriptor matching).
  features:
    # Where correspondences come from: KLT corners + pyramidal LK, ORB or SIFT matching. One of: klt, orb, sift.
    kind: klt
    # Corners (KLT) or keypoints (ORB/SIFT) per frame. Must be at least 8.
    max_features: 200
    # goodFeaturesToTrack quality level, in (0, 1). Must lie in (0, 1).
    quality_level: 0.01
    # Minimum corner spacing, pixels. Must not be negative.
    min_distance: 8.0
    # Lucas-Kanade window side, pixels (odd). Must be odd and at least 3.
    klt_window: 11
    # Pyramid levels above the base image. Must lie in [0, 8].
    klt_levels: 3
    # Forward-backward LK check: drop tracks that err more, pixels. Must be positive.
    max_fb_error: 1.0
    # Pyramid level goodFeaturesToTrack runs on (0 = full resolution, 1 = half); at most klt_levels. Must not be negative.
    detect_level: 1
    # Lucas-Kanade iterations per pyramid level. Must be at least 1.
    klt_iterations: 30
    # Spread KLT corners over a grid x grid partition (each cell takes at most max_features / grid^2 first); 0 = off. Must lie in [0, 32].
    grid: 4
    # Lowe ratio test for SIFT matching. Must lie in (0, 1].
    ratio: 0.8
    # Fewer correspondences than this: the ego-motion is not ok. Must be at least 3.
    min_correspondences: 12
  # Jung & Sukhatme's two-pass (iterated) least squares.
  two_pass:
    # Inlier threshold |f(t+1) - T0(f(t))| < epsilon, pixels; the cap when robust_epsilon is on. Must be positive.
    epsilon: 2.0
    # Per-pass threshold median(r) + mad_factor * 1.4826 * MAD(r) over the residuals, clamped to [epsilon_min, epsilon].
    robust_epsilon: true
    # Multiple of the robust residual spread used as the threshold. Must be positive.
    mad_factor: 3.0
    # Lower bound of the robust threshold, pixels. Must be positive.
    epsilon_min: 0.5
    # Iterate until the inlier set stops changing, at most this many passes (>= 2). Must be at least 2.
    max_passes: 5
    # Share of correspondences with the smallest residuals kept by each trimmed (LTS) refit before thresholding. Must lie in (0, 1].
    trim: 0.3
    # Trimmed refits before the Jung-Sukhatme passes (0 = plain two-pass). Must not be negative.
    trim_passes: 3
  # Closed-form affine from the three best matches.
  three_best:
    # Reject triples whose triangle is smaller than this share of the frame area. Must lie in (0, 0.5).
    min_triangle_area: 0.1
    # Top-ranked matches searched for a well-spread triple. Must be at least 3.
    candidates: 100
  # OpenCV's RANSAC fit (estimateAffine2D / findHomography), the baseline.
  ransac:
    # Reprojection threshold, pixels. Must be positive.
    threshold: 1.0
    # Maximum RANSAC iterations. Must be at least 1.
    max_iters: 2000
    # RANSAC confidence, in (0, 1). Must lie in (0, 1).
    confidence: 0.995
  # Thoduka et al.'s Fourier-Mellin similarity registration.
  fourier_mellin:
    # Phase-correlation response below this: the ego-motion is not ok. Must lie in [0, 1].
    min_peak: 0.05
    # Side of the log-polar image, pixels. Must be at least 32.
    log_polar_size: 256
    # Exponent of the Reddy-Chatterji high-pass emphasis (1 - X)(2 - X) on the Fourier magnitudes; 0 = off. Must not be negative.
    high_pass: 1.0
    # Exponent w of the cross-power normalisation C / |C|^w in the log-polar correlation (1 = phase correlation, 0 = cross-correlation). Must lie in [0, 1].
    polar_whitening: 0.5
    # Wider frames are registered on a copy downscaled by an integer factor (0 = always full resolution). Must be 0 or at least 64.
    max_work_width: 320
    # Also try rotation + 180 degrees and keep the stronger translation peak.
    resolve_180: true
    # Rotation-scale peaks tried; the candidate that aligns most of the frame wins. Must lie in [1, 8].
    candidates: 2
    # Refinement passes: patch-grid phase correlation, robust similarity fit to the shifts (0 = off). Must lie in [0, 5].
    refine_passes: 1
    # Patches per side of the refinement grid. Must lie in [2, 8].
    refine_grid: 4
    # Grey-level standard deviation below which a frame is too uniform to register. Must not be negative.
    min_texture: 2.0
  # Jung et al.'s epipolar background split: Harris corners + descriptors, F, split by epipolar distance.
  epipolar:
    # Descriptor of the Harris corners (klt is not a descriptor). One of: klt, orb, sift.
    descriptor: sift
    # Harris corners per frame. Must be at least 8.
    max_corners: 1000
    # Corner response threshold relative to the strongest. Must lie in (0, 1).
    harris_quality: 0.001
    # Harris detector free parameter. Must lie in (0, 0.25).
    harris_k: 0.04
    # Minimum corner spacing, pixels. Must not be negative.
    min_distance: 6.0
    # Lowe ratio test on the two nearest descriptors. Must lie in (0, 1].
    ratio: 0.7
    # Keypoint size given to the descriptor, pixels; 0 = the descriptor's default (SIFT 4, ORB 31). Must not be negative.
    descriptor_size: 0.0
    # Epipolar distance above which a feature is foreground, pixels. Must be positive.
    threshold: 1.0
    # Threshold of the first split when F comes from the IMU, pixels; steps down to threshold over the iterations.
    prior_threshold: 3.0
    # Split / eight-point refit rounds (Jung et al.: three suffice). Must lie in [1, 20].
    iterations: 3
    # Each refit drops the background's outliers by least median of squares before the eight-point fit (false = Jung et al.'s plain fit).
    robust_refit: true
    # RANSAC confidence for F (without IMU, and the final outlier removal). Must lie in (0, 1).
    ransac_confidence: 0.999
    # Inlier threshold of RANSAC F without IMU and of the final outlier removal, pixels. Must be positive.
    ransac_threshold: 0.3
    # Fewer background features: the ego-motion is not ok. Must be at least 8.
    min_background: 15
    # Static-camera branch when the IMU rotation is below this, degrees (and the translation below static_translation). Must not be negative.
    static_rotation_deg: 0.05
    # Static-camera branch: IMU translation below this, metres. Must not be negative.
    static_translation: 0.005
    # Static camera: features that moved more than this are foreground, pixels. Must be positive.
    static_displacement: 1.5
    # Fit the warp on the background features with RANSAC (ransac.threshold) instead of least squares.
    robust_warp: false
    # Sub-pixel Lucas-Kanade refinement of each match: window side, pixels (0 = off). Must be 0 or odd and at least 5.
    refine_window: 11
    # Drop a match that refinement moves farther than this, pixels. Must be positive.
    refine_max_shift: 6.0

# Which measurement model the particle filter weighs its particles by.
evidence:
  # Measurement model of the particle filter: the ego-compensated frame difference (compensation.*). One of: difference.
  kind: difference

# Ego-motion-compensated difference image (the difference evidence).
compensation:
  # Shrink the valid region R by this many pixels. Must not be negative.
  margin: 4
  # Gaussian blur kernel side applied before differencing (0 = off). Must be 0 or odd and at least 3.
  blur: 3
  # Differences below this (in [0, 1]) are set to 0. Must lie in [0, 1).
  noise_floor: 0.04
  # Damp differences at strong gradients of the warped frame: d * g0 / (g0 + |grad|) with g0 this value (0 = off). Must not be negative.
  gradient_suppression: 20.0
  # Also compute the uncompensated difference (for panels).
  keep_raw_diff: true

# Adaptive particle filter (Jung & Sukhatme's Eq. 7-9, KLD-sampling after Fox 2003).
filter:
  # KLD lower bound on the particle count. Must be at least 1.
  n_min: 500
  # KLD upper bound on the particle count. Must lie in [1, 10000000].
  n_max: 5000
  # KLD error bound epsilon. Must lie in (0, 1).
  kld_epsilon: 0.05
  # KLD: the bound holds with probability 1 - delta. Must lie in (0, 1).
  kld_delta: 0.01
  # KLD histogram bin side for position, pixels. Must be positive.
  bin_size: 8.0
  # KLD histogram bin side for velocity, pixels/frame. Must be positive.
  bin_velocity: 4.0
  # Side m of the likelihood window of Eq. 9, pixels (odd). Must be at least 1.
  window: 9
  # Added to every window mean, so no weight is 0. Must be positive.
  likelihood_floor: 0.001
  # Weight = (mean + floor)^power; sharpens Eq. 9. Must be positive.
  likelihood_power: 1.0
  # Std of the position noise of Eq. 8, pixels. Must not be negative.
  position_noise: 2.0
  # Std of the velocity random walk, pixels/frame. Must not be negative.
  velocity_noise: 1.0
  # v(t+1) = damping * v(t) + noise. Must lie in [0, 1].
  velocity_damping: 0.9
  # Share of each generation drawn fresh from the difference image. Must lie in [0, 1].
  inject_evidence: 0.1
  # Share of each generation drawn uniformly over the frame. Must lie in [0, 1].
  inject_uniform: 0.02
  # Rescale each mode of mass M to M^mode_balance before resampling (1 = plain weights, 0 = equal modes). Must lie in [0, 1].
  mode_balance: 1.0
  # Random seed; the same seed gives the same particles.
  seed: 1
  # Particles per random stream (fixed, so results do not depend on threads). Must be at least 1.
  chunk: 256

# Clustering of particles into object boxes.
cluster:
  # Occupancy grid cell, pixels. Must be positive.
  cell: 6.0
  # Drop clusters lighter than this share of the total weight. Must lie in [0, 1].
  min_mass: 0.005
  # Drop clusters with fewer particles than this. Must be at least 1.
  min_particles: 8
  # A grid cell is occupied when its weight reaches this multiple of the mean particle weight (1/N). Must not be negative.
  min_cell_weight: 0.5
  # Grow the box over the connected support of the difference image near the cluster.
  grow_box: true
  # Difference above this counts as support when growing the box. Must lie in [0, 1].
  support_threshold: 0.08
  # Per cluster, support above min(support_threshold, max(this * mean difference in the core box, 0.02)); 0 = fixed. Must lie in [0, 1].
  support_relative: 0.5
  # Drop boxes larger than this share of the frame. Must lie in (0, 1].
  max_box_area: 0.5

# Track management: association, confirmation, smoothing.
tracks:
  # Maximum centre distance for association, pixels. Must be positive.
  gate: 60.0
  # Also accept an association when IoU exceeds this (0 = unused). Must lie in [0, 1].
  min_iou_gate: 0.0
  # Hits that turn a tentative track into a confirmed one. Must be at least 1.
  confirm_hits: 3
  # Misses that end a track. Must not be negative.
  max_misses: 4
  # Exponential smoothing of the box (0 = none, towards 1 = frozen). Must lie in [0, 1).
  box_smoothing: 0.5
  # Centres kept for drawing the trail. Must not be negative.
  trail_length: 20
  # Confirm a track only when it moves on its own (ego-motion removed) at this many pixels/frame; 0 = off. Must not be negative.
  min_own_speed: 0.5

# Take no ego-motion features inside the confirmed tracks of the previous frame.
exclude_tracked: false

# Grow each excluded track box by this share of its size on every side. Must lie in [0, 1].
exclude_margin: 0.1

# Worker threads; 0 = all cores. Results do not depend on it. Must not be negative.
threads: 0

# Thoduka et al.'s threshold detection over the compensated difference: threshold, edge mask, morphology, blobs.
detection:
  # Foreground is I_d > max(threshold, noise_factor * quantile of I_d over R). Must lie in (0, 1).
  threshold: 0.06
  # Quantile of I_d over R that sets the noise level (read from a histogram). Must lie in [0, 1].
  quantile: 0.9
  # Multiple of that quantile a foreground pixel must exceed. Must not be negative.
  noise_factor: 2.0
  # A pixel is unexplained when no shift of up to this many pixels (0-1) explains it, cur vs warped prev both ways; 0 = gate off. Must lie in [0, 1].
  shift_tolerance: 1.0
  # Blobs with a smaller share of unexplained pixels are dropped (residue). Must lie in [0, 1].
  gate_min_share: 0.1
  # Gaussian blur side applied to the current frame before that gate; must match compensation.blur (0 = none). Must be 0 or odd and in [3, 31].
  gate_blur: 3
  # Mask out straight edges (registration errors).
  edge_mask: true
  # Where straight edges are found: Canny on the frame, or the thresholded difference (Thoduka et al.'s literal variant). One of: frame, threshold.
  edge_source: threshold
  # Canny hysteresis low threshold, grey levels. Must not be negative.
  canny_low: 40.0
  # Canny hysteresis high threshold, grey levels.
  canny_high: 120.0
  # A segment whose oriented rectangle has long / short side at least this is a straight edge. Must be at least 1.
  edge_aspect: 6.0
  # Segments whose oriented rectangle is shorter than this are kept, pixels. Must be at least 2.
  edge_min_length: 20
  # Half-width added around a straight edge's rectangle, pixels. Must lie in [0, 50].
  edge_band: 3
  # Side of the closing that joins broken lines (0 = off). Must lie in [0, 31].
  close_size: 5
  # Side of the opening after it that drops speckle (0 = off). Must lie in [0, 31].
  open_size: 0
  # Foreground pixels closer than this end up in one blob, pixels. Must lie in [1, 100].
  cluster_distance: 9
  # Blobs with fewer foreground pixels are dropped. Must be at least 1.
  min_pixels: 40
  # Boxes narrower or lower than this are dropped, pixels. Must be at least 1.
  min_box_side: 6
  # Boxes whose foreground share is below this are dropped. Must lie in [0, 1].
  min_fill: 0.15
  # Boxes larger than this share of the frame are dropped. Must lie in (0, 1].
  max_box_area: 0.5

# Min & Huang's stereo-motion fusion: SGBM disparity, mixed flow, visual odometry, residual flow (docs/stereo.md).
stereo:
  # SGBM disparity search range, pixels (rounded up to a multiple of 16). Must lie in [1, 512].
  num_disparities: 64
  # SGBM matching block side, pixels (odd). Must be odd and in [1, 31].
  block_size: 5
  # SGBM uniqueness ratio, percent. Must lie in [0, 100].
  uniqueness: 10
  # SGBM speckle filter region size (0 = off). Must not be negative.
  speckle_window: 100
  # SGBM speckle filter disparity range. Must not be negative.
  speckle_range: 2
  # SGBM left-right check tolerance, pixels (-1 = off). Must be at least -1.
  disp12_max_diff: 1
  # SGBM MODE_SGBM_3WAY (else MODE_SGBM).
  three_way: true
  # Disparities below this are invalid, pixels. Must not be negative.
  min_disparity: 0.5
  # Mixed flow between consecutive left frames: DIS (preset) or Farneback. One of: dis-ultrafast, dis-fast, dis-medium, farneback.
  flow: dis-medium
  # Dense flow against the previous frame warped by the ego flow (the residual directly), odometry on LK tracks; false: Min & Huang's mixed flow first.
  compensated_flow: true
  # Harris corners detected for the visual odometry. Must be at least 6.
  vo_corners: 400
  # goodFeaturesToTrack quality level of those corners. Must lie in (0, 1).
  vo_quality: 0.005
  # Minimum corner spacing, pixels. Must not be negative.
  vo_min_distance: 8.0
  # compensated_flow: Lucas-Kanade window side, pixels. Must be at least 3.
  vo_klt_window: 21
  # compensated_flow: Lucas-Kanade pyramid levels above the base. Must lie in [0, 8].
  vo_klt_levels: 3
  # compensated_flow: forward-backward Lucas-Kanade check, pixels. Must be positive.
  vo_max_fb_error: 1.0
  # Use only corners on the ground plane (Min & Huang's height constraint, Eq. 8).
  vo_ground_only: false
  # Draw the RANSAC samples from ground points only (when at least 6), inliers counted over all corners.
  vo_ground_seed: true
  # Camera height above the ground, metres (ground points). Must be positive.
  camera_height: 1.5
  # Downward tilt of the optical axis, degrees (ground points). Must lie in (-80, 80).
  camera_tilt_deg: 0.0
  # Height band of ground points, metres (ground points). Must be positive.
  ground_tolerance: 0.25
  # Eq. 7 with the matched position in the depth-change terms (exact in translation); false: the literal instantaneous model.
  vo_discrete: true
  # RANSAC inlier threshold on the flow residual, pixels. Must be positive.
  vo_threshold: 1.5
  # RANSAC iterations over 3-point samples. Must be at least 1.
  vo_iterations: 300
  # Refine the rigid motion on the inliers with cv::solvePnPRefineLM.
  vo_refine: true
  # Fewer inlier corners: the motion is not ok. Must be at least 3.
  vo_min_points: 12
  # A smaller share of the points as inliers: the motion is not ok. Must lie in [0, 1].
  vo_min_inlier_share: 0.25
  # RANSAC random seed.
  vo_seed: 1
  # Divide the residual flow by its predicted std (flow and disparity noise); false: pixels.
  residual_normalize: true
  # Assumed std of the mixed flow, pixels (residual_normalize). Must be positive.
  flow_sigma: 0.5
  # Assumed std of the disparity, pixels (residual_normalize). Must not be negative.
  disparity_sigma: 0.25
  # Evidence = clamp((r - residual_floor) / residual_scale, 0, 1). Must not be negative.
  residual_floor: 2.0
  # See residual_floor (sigmas, or pixels without residual_normalize). Must be positive.
  residual_scale: 6.0
  # Pixels this close to the border are invalid. Must not be negative.
  margin: 4
  # Pixels whose 5x5 mean horizontal gradient (|Sobel x|, grey levels) is below this are invalid (Min & Huang compute on edges only); 0 = off. Must not be negative.
  min_texture: 4.0
  # Min & Huang's boxes: lower bound of the Otsu threshold on the residual. Must not be negative.
  seg_min_threshold: 3.0
  # Min & Huang's boxes: closing before connected components (0 = off). Must be 0 or in [2, 51].
  seg_close: 5
  # Min & Huang's boxes: components with fewer pixels are dropped. Must be at least 1.
  seg_min_area: 80
  # Min & Huang's boxes: boxes narrower or lower than this are dropped, pixels. Must be at least 1.
  seg_min_side: 8
  # Min & Huang's boxes: larger boxes than this share of the frame are dropped. Must lie in (0, 1].
  seg_max_box_area: 0.5

# Overlay video / PNG renderer; sizes are output pixels.
render:
  # Three labelled panels side by side (raw difference, compensated difference, particles); false: the overlay alone.
  panels: false
  # Scale of the frame before drawing; 0 = automatic (see upscale_below, downscale_above). Must lie in [0, 8].
  scale: 0.0
  # Automatic scale: frames narrower than this are doubled. Must not be negative.
  upscale_below: 480
  # Automatic scale: wider frames are halved until they fit (0 = never). Must not be negative.
  downscale_above: 1280
  # Particle dot radius, output pixels (0 = one pixel). Must lie in [0, 16].
  particle_radius: 2
  # Draw at most this many particles (an even subsample beyond). Must not be negative.
  max_particles: 5000
  # Colour map of particle weights, low to high. One of: turbo, inferno, viridis, magma, plasma, jet, hot, bone.
  particle_colormap: turbo
  # Colour map of the difference panels. One of: turbo, inferno, viridis, magma, plasma, jet, hot, bone.
  diff_colormap: inferno
  # Differences at or above this get the top colour. Must lie in (0, 1].
  diff_display_max: 0.25
  # Weights are coloured on a log scale spanning this many decades below the largest. Must lie in (0, 12].
  weight_decades: 2.0
  # Multiplier on the frame under the overlay, so dots stand out. Must lie in [0, 1].
  frame_brightness: 0.65
  # Recent track centres drawn as a trail (0 = none). Must not be negative.
  trail_length: 20
  # cv::putText scale for a 640-pixel-wide panel; grows with width. Must lie in [0.2, 4].
  font_scale: 0.5
  # Also draw tentative tracks (thin, grey, no id label).
  draw_tentative: false
  # Draw each cluster's 2-sigma covariance ellipse.
  draw_clusters: true

# Scoring against ground truth (docs/evaluation.md has every definition).
eval:
  # Match when IoU >= iou (precision/recall, CLEAR MOT, IDF1). Must lie in (0, 1].
  iou: 0.5
  # Thoduka et al.'s true positive: overlap > omega_b of the detection's area... Must lie in [0, 1).
  omega_b: 0.5
  # ... and > omega_g of the ground-truth box's area. Must lie in [0, 1).
  omega_g: 0.5
  # Ground-truth classes scored (MOTChallenge column 8; 1 = pedestrian); others are ignore regions.
  classes: [1]
