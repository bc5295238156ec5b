"""facetrack: face tracking with one ordinary camera, and blendshape animation of a 3D avatar.

The C++ library's API, bound thinly (the C++ API is the source of truth)::

    import cv2, facetrack
    model = facetrack.FaceModel.load()              # the shipped model
    aligner = facetrack.ImageAligner(model)          # ft-track --images' defaults
    r = aligner.align(cv2.imread("face.jpg"))        # r.found, r.confidence, r.landmarks (68, 2)
    tracker = facetrack.Tracker(model)               # ft-track --video's defaults
    animator = facetrack.Animator(facetrack.Avatar.load("ict-face.glb"))
    t = tracker.track(frame)                         # t.success, t.landmarks, t.pose
    coefficients = animator.push(t, timestamp)       # {"jawOpen": 0.31, ...}

Images are numpy arrays as cv2 gives them (HxW grey or HxWx3 BGR, uint8), read in place. Bad
input raises facetrack.Error (a RuntimeError) with the library's message; a lost face is a status.
Options are classes that mirror the C++ structs (FitOptions, TrackerOptions, ...): keyword
arguments, attributes, validate(). Every call that fits releases the GIL.
"""

from ._facetrack import (  # noqa: F401  (the public API)
    __version__,
    Animator,
    Avatar,
    CalibrationMode,
    DeformationTransferOptions,
    DetectionSource,
    ExpressionTransfer,
    Error,
    FaceDetection,
    FaceDetectorOptions,
    FaceModel,
    FaceView,
    FineTextureStepOptions,
    FitMethod,
    FitOptions,
    FitStatus,
    HeadPoseEstimator,
    ImageAligner,
    ImageAlignment,
    KeyShapeOptions,
    LandmarkFitOptions,
    LandmarkSmoothingOptions,
    MirroredFitOptions,
    NeutralCalibrationOptions,
    NeutralFrameOptions,
    ProfileRefitOptions,
    RegionWeights,
    ResponseApproximation,
    ResponseMapStepOptions,
    RetargetOptions,
    SequenceRetargetOptions,
    SequenceRetargetStatistics,
    TextureDescent,
    TextureScaling,
    TrackedFrame,
    Tracker,
    TrackerOptions,
    TrackerStatistics,
    TrackStatus,
    WeakPerspectivePose,
    to_gray,
)

__all__ = [name for name in dir() if not name.startswith("_")]
