# Type stubs of the facetrack package (the compiled module facetrack._facetrack), for editors and
# type checkers. tests/python/test_stub.py checks that they name exactly what the module has.

import enum
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_PathLike = Union[str, os.PathLike[str]]
#: HxW (grey) or HxWxC (C = 1, 3 or 4: grey, BGR, BGRA) of uint8 (or uint16, float32/64 in [0, 1]).
_Image = npt.NDArray[Any]
_FloatArray = npt.NDArray[np.float64]

class Error(RuntimeError):
    """Bad input: a missing or corrupt file, an image or option the library cannot take."""

def to_gray(image: _Image) -> npt.NDArray[np.uint8]:
    """The 8-bit grey image the library fits for `image` (ft-track's conversion)."""

# --- enums ----------------------------------------------------------------------------------

class FitMethod(enum.Enum):
    Clm = 0
    ClmAam = 1
    def __init__(self, word: Union[int, str]) -> None: ...
    @property
    def word(self) -> str: ...

class TextureDescent(enum.Enum):
    Auto = 0
    ProjectOut = 1
    Learned = 2
    def __init__(self, word: Union[int, str]) -> None: ...
    @property
    def word(self) -> str: ...

class ResponseApproximation(enum.Enum):
    Gaussian = 0
    KdeMeanShift = 1
    def __init__(self, word: Union[int, str]) -> None: ...
    @property
    def word(self) -> str: ...

class TextureScaling(enum.Enum):
    HessianTrace = 0
    CostRatio = 1
    def __init__(self, word: Union[int, str]) -> None: ...
    @property
    def word(self) -> str: ...

class FitStatus(enum.Enum):
    Converged = 0
    MaxIterations = 1
    NonFiniteStep = 2
    BadStart = 3
    Diverged = 4
    def __init__(self, word: Union[int, str]) -> None: ...
    @property
    def word(self) -> str: ...

class DetectionSource(enum.Enum):
    Cascade = 0
    Hog = 1
    Padded = 2

class FaceView(enum.Enum):
    Frontal = 0
    PositiveYaw = 1
    NegativeYaw = 2

class TrackStatus(enum.Enum):
    Tracked = 0
    Redetected = 1
    Lost = 2

class CalibrationMode(enum.Enum):
    Offline = 0
    Live = 1

class ExpressionTransfer(enum.Enum):
    Displacement = 0
    Deformation = 1

# --- options (each mirrors the C++ struct of the same name) ---------------------------------

class FitOptions:
    windows: List[int]
    rigid_iterations: int
    iterations: int
    prior_weight: float
    clamp_sd: float
    shape_modes: int
    tolerance: float
    approximation: ResponseApproximation
    final_approximation: ResponseApproximation
    covariance_floor: float
    subpixel_peak: bool
    kde_sigma: float
    temperatures: List[float]
    parallel: bool
    method: FitMethod
    texture_weight: float
    adaptive_texture_weight: bool
    texture_weight_update_iterations: int
    texture_scaling: TextureScaling
    texture_scale_factor: float
    texture_levels: int
    texture_modes: int
    texture_blur: float
    texture_descent: TextureDescent
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class FaceDetectorOptions:
    frontal_cascade: _PathLike
    profile_cascade: _PathLike
    scale_factor: float
    min_neighbours: int
    min_face_fraction: float
    max_image_side: int
    rotated_search_degrees: float
    rotated_min_confidence: float
    upright_min_confidence: float
    hog_fallback: bool
    hog_upsample_max_side: int
    padded_search_border: float
    padded_search_min_face: float
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class ProfileRefitOptions:
    enabled: bool
    head_pose: HeadPoseEstimator
    min_yaw_degrees: float
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class MirroredFitOptions:
    enabled: bool
    max_disagreement: float
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class FineTextureStepOptions:
    enabled: bool
    window: int
    texture_weight: float
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class ResponseMapStepOptions:
    enabled: bool
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class TrackerOptions:
    detection_fit: FitOptions
    detection_fine_texture_step: FineTextureStepOptions
    detection_response_map_step: ResponseMapStepOptions
    tracking_fit: FitOptions
    detector: FaceDetectorOptions
    min_confidence: float
    cut_correlation: float
    redetect_interval: int
    complete_search_interval: int
    complete_searches_after_loss: int
    local_redetection: bool
    motion_prediction: bool
    profile_views: bool
    detection_profile_refit: bool
    profile_enter_degrees: float
    profile_leave_degrees: float
    own_texture_weight: float
    own_texture_update: float
    own_texture_update_interval: int
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class RegionWeights:
    jaw: float
    brows: float
    lips: float
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class RetargetOptions:
    prior_weight: float
    coefficient_weight: float
    sparsity_weight: float
    antagonist_weight: float
    antagonists: List[Tuple[str, str]]
    reference_inter_ocular: float
    reference_noise: float
    adapt_to_noise: bool
    noise_time_constant: float
    weights: RegionWeights
    alternations: int
    pose_iterations: int
    joint_iterations: int
    coefficient_lower_bound: float
    excluded_prefixes: List[str]
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class NeutralFrameOptions:
    search_seconds: float
    max_rotation_degrees: float
    rotation_penalty: float
    fitted_candidates: int
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class NeutralCalibrationOptions:
    rounds: int
    neutral_share: float
    rest_levels: bool
    rest_quantile: float
    turn_trends: bool
    lower_bound: float
    prior_frames: float
    robust_threshold: float
    max_frames: int
    fit_alternations: int
    fit_joint_iterations: int
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class LandmarkFitOptions:
    iterations: int
    max_modes: int
    landmark_noise: float
    weights: RegionWeights
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class DeformationTransferOptions:
    anchor_weight: float
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class KeyShapeOptions:
    expressions: ExpressionTransfer
    deformation: DeformationTransferOptions
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class LandmarkSmoothingOptions:
    radius: int
    target_noise: float
    noise_frames: int
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

class SequenceRetargetOptions:
    retarget: RetargetOptions
    mode: CalibrationMode
    neutral_frame: int
    neutral: NeutralFrameOptions
    calibration: NeutralCalibrationOptions
    landmark_fit: LandmarkFitOptions
    neutral_from_image: bool
    key_shapes: KeyShapeOptions
    choose_expression_transfer: bool
    max_model_distance: float
    smoothing: LandmarkSmoothingOptions
    live_smoothing_radius: int
    live_window_seconds: float
    refine_seconds: float
    refine_in_background: bool
    def __init__(self, **options: Any) -> None: ...
    def validate(self) -> None: ...

# --- geometry -------------------------------------------------------------------------------

class WeakPerspectivePose:
    rotation: _FloatArray
    scale: float
    translation: _FloatArray
    def __init__(self) -> None: ...
    def project(self, points: _FloatArray) -> _FloatArray: ...
    @property
    def row(self) -> _FloatArray:
        """Rx, Ry, Rz, scale, Tx, Ty: the pose columns of ft-track's CSV."""

class HeadPoseEstimator:
    def __init__(self, mean_head: Optional[_FloatArray] = None) -> None: ...
    @staticmethod
    def load_landmarks_3d(path: _PathLike) -> HeadPoseEstimator: ...
    @property
    def empty(self) -> bool: ...
    @property
    def mean_head(self) -> _FloatArray: ...
    def estimate(self, landmarks: _FloatArray) -> WeakPerspectivePose: ...
    def project(self, pose: WeakPerspectivePose) -> _FloatArray: ...

# --- tracking -------------------------------------------------------------------------------

class FaceModel:
    @staticmethod
    def load(path: Optional[_PathLike] = None) -> FaceModel:
        """Loads a model file; without a path, the shipped model."""
    @staticmethod
    def default_path() -> os.PathLike[str]: ...
    @property
    def num_landmarks(self) -> int: ...
    @property
    def num_shape_modes(self) -> int: ...
    @property
    def has_texture(self) -> bool: ...
    @property
    def has_profile_views(self) -> bool: ...
    @property
    def has_still_image_patches(self) -> bool: ...
    @property
    def has_fine_texture_regressor(self) -> bool: ...
    @property
    def has_response_map_regressor(self) -> bool: ...
    @property
    def head_pose(self) -> HeadPoseEstimator: ...

class FaceDetection:
    @property
    def box(self) -> Tuple[float, float, float, float]: ...
    @property
    def rotation(self) -> float: ...
    @property
    def neighbours(self) -> int: ...
    @property
    def source(self) -> DetectionSource: ...

class ImageAlignment:
    @property
    def found(self) -> bool: ...
    @property
    def confidence(self) -> float: ...
    @property
    def landmarks(self) -> Optional[_FloatArray]:
        """(68, 2) float64, 0-based pixels (x, y); None without a face."""
    @property
    def detection(self) -> Optional[FaceDetection]: ...
    @property
    def fit_status(self) -> Optional[FitStatus]: ...
    @property
    def reason(self) -> str: ...
    @property
    def view(self) -> FaceView: ...
    @property
    def boxes_fitted(self) -> int: ...
    @property
    def mirrored_fit_averaged(self) -> bool: ...

class ImageAligner:
    def __init__(self, model: FaceModel, fit_options: Optional[FitOptions] = None,
                 detector_options: Optional[FaceDetectorOptions] = None,
                 profile_refit: Optional[ProfileRefitOptions] = None,
                 mirrored_fit: Optional[MirroredFitOptions] = None,
                 fine_texture_step: Optional[FineTextureStepOptions] = None,
                 response_map_step: Optional[ResponseMapStepOptions] = None) -> None: ...
    def align(self, image: _Image) -> ImageAlignment:
        """The landmarks of the largest face (HxW uint8 grey or HxWx3 uint8 BGR, read in place)."""

class TrackedFrame:
    @property
    def success(self) -> bool: ...
    @property
    def status(self) -> TrackStatus: ...
    @property
    def reason(self) -> str: ...
    @property
    def confidence(self) -> float: ...
    @property
    def texture_cost(self) -> float: ...
    @property
    def landmarks(self) -> Optional[_FloatArray]:
        """(68, 2) float64, 0-based pixels; None when lost."""
    @property
    def pose(self) -> Optional[_FloatArray]:
        """Rx, Ry, Rz (radians), scale, Tx, Ty (pixels) as in ft-track's CSV; None when lost."""
    @property
    def head_pose(self) -> Optional[WeakPerspectivePose]: ...
    @property
    def view(self) -> FaceView: ...

class TrackerStatistics:
    @property
    def frames(self) -> int: ...
    @property
    def tracked(self) -> int: ...
    @property
    def redetections(self) -> int: ...
    @property
    def local_redetections(self) -> int: ...
    @property
    def profile_frames(self) -> int: ...
    @property
    def detector_runs(self) -> int: ...
    @property
    def complete_searches(self) -> int: ...
    @property
    def cuts(self) -> int: ...

class Tracker:
    def __init__(self, model: FaceModel, options: Optional[TrackerOptions] = None,
                 head_pose: Optional[HeadPoseEstimator] = None) -> None: ...
    def track(self, frame: _Image) -> TrackedFrame:
        """Tracks the next frame of the video (as cv2.VideoCapture.read gives it)."""
    def reset(self) -> None: ...
    @property
    def statistics(self) -> TrackerStatistics: ...
    @property
    def options(self) -> TrackerOptions: ...

# --- animation ------------------------------------------------------------------------------

class Avatar:
    @staticmethod
    def load(path: _PathLike, landmark_file: Optional[_PathLike] = None) -> Avatar:
        """A glTF 2.0 file (.glb/.gltf) or an OBJ folder, as ft-track --avatar."""
    @property
    def path(self) -> os.PathLike[str]: ...
    @property
    def names(self) -> List[str]: ...
    @property
    def num_vertices(self) -> int: ...
    @property
    def num_blendshapes(self) -> int: ...
    @property
    def neutral(self) -> _FloatArray: ...
    @property
    def triangles(self) -> npt.NDArray[np.int32]: ...
    @property
    def landmark_indices(self) -> List[int]: ...
    def evaluate(self, coefficients: Union[Mapping[str, float], Sequence[float], _FloatArray]) -> _FloatArray: ...
    def landmarks(self, coefficients: Union[Mapping[str, float], Sequence[float], _FloatArray]) -> _FloatArray: ...

class SequenceRetargetStatistics:
    @property
    def frames(self) -> int: ...
    @property
    def retargeted(self) -> int: ...
    @property
    def failed_solves(self) -> int: ...
    @property
    def calibrations(self) -> int: ...
    @property
    def rms_error(self) -> float: ...

class Animator:
    def __init__(self, avatar: Avatar, options: Optional[SequenceRetargetOptions] = None,
                 prior: Optional[_PathLike] = None, landmark_mean: Optional[_PathLike] = None,
                 landmark_basis: Optional[_PathLike] = None) -> None: ...
    @staticmethod
    def default_options() -> SequenceRetargetOptions: ...
    def push(self, tracked: TrackedFrame, timestamp: float) -> Dict[str, float]:
        """The frame's blendshape coefficients by name ({} without a face)."""
    def recalibrate(self) -> None: ...
    @property
    def pose(self) -> Optional[_FloatArray]: ...
    @property
    def blendshape_names(self) -> List[str]: ...
    @property
    def calibration_report(self) -> str: ...
    @property
    def statistics(self) -> SequenceRetargetStatistics: ...
