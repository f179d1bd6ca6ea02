"""Schema of the `extract` stage: real videos, image folders and public dataset layouts -> prepared subject."""

from __future__ import annotations

from dataclasses import dataclass, field

from smaga.errors import SmagaError

# one reader module per source kind (smaga.extract.stage.READERS) and the mask methods (smaga.extract.masking)
SOURCES = ("video", "images", "zju_mocap", "people_snapshot", "dress4d")
MASK_METHODS = ("auto", "files", "video", "clean_plate", "chroma")


@dataclass
class MaskConfig:
    """Where the person masks come from, and how computed masks are cleaned (docs/extract.md#masks)."""

    method: str = "auto"  # auto (the layout's masks; error if it has none) | files | video | clean_plate | chroma
    path: str = ""  # files: a folder of mask images; video: a mask video (both indexed like the input frames)
    background: str = ""  # clean_plate: an image of the empty scene (same size as the input)
    background_frames: list[int] = field(default_factory=list)  # clean_plate: [start, end) input frames that
    # show the empty scene (video / images sources), median-combined; used when `background` is empty
    threshold: float = 0.15  # clean_plate: RGB distance (sRGB, 0-1 per channel) above which a pixel is person
    key_color: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])  # chroma: backdrop sRGB colour
    key_threshold: float = 0.3  # chroma: RGB distance to key_color below which a pixel is backdrop
    open_radius: int = 1  # computed masks: binary opening disk radius (px), removes speckle
    close_radius: int = 2  # computed masks: binary closing disk radius (px), bridges thin gaps
    min_object_area: int = 64  # computed masks: connected components smaller than this (px) are dropped
    max_hole_area: int = 256  # computed masks: holes smaller than this (px) are filled
    min_area_fraction: float = 1e-3  # any mask covering less of its image than this is an error (empty mask)


@dataclass
class PoseConfig:
    """Body poses: the dataset's SMPL parameters, or a user file (schema in docs/extract.md#poses)."""

    file: str = ""  # user npz (rows indexed like the input frames); empty = the dataset's own SMPL parameters
    smpl_model: str = ""  # SMPL model file (.pkl or .npz, from smpl.is.tue.mpg.de); needed for SMPL poses


@dataclass
class ExtractConfig:
    """`smaga extract source=KIND input=PATH subject.name=NAME`: one source kind per reader module."""

    source: str = "video"  # video | images | zju_mocap | people_snapshot | dress4d
    input: str = ""  # video file, image folder, or the dataset folder of one subject / take (required)
    split: str = "default"  # named split preset (docs/extract.md#splits); default = the source's standard one
    camera: str = ""  # dress4d: training camera id (empty = 0004); others ignore it and say so if set
    start: int = 0  # first input frame
    end: int = -1  # one past the last input frame; -1 = to the end
    stride: int = 1  # keep every stride-th frame from start
    max_frames: int = 0  # keep at most this many frames; 0 = no limit
    holdout: float = 0.0  # video / images / custom splits: trailing fraction of frames held out as test_pose
    takes: str = ""  # video / images: a JSON of the input's takes (sequences, their split, unscored frames);
    # replaces the frame selection and holdout (docs/extract.md#takes)
    test_view_every: int = 30  # dress4d / zju presets: held-out cameras see every k-th training frame
    linear: bool = False  # images: treat non-EXR input as linear light (EXR always is); converted to sRGB
    fps: float = 0.0  # frame rate of image folders (video: read from the file; datasets: known); 0 = 30
    fov_deg: float = 50.0  # video / images without user cameras: horizontal field of view of the camera
    camera_distance: float = 3.0  # video / images without user cameras: camera on -Y at this distance (m) ...
    camera_height: float = 1.0  # ... and this height (m), looking along +Y (world z up)
    allow_pickle: bool = False  # read the pickles some layouts ship (ZJU-MoCap annots / params, 4D-Dress .pkl, an
    # SMPL .pkl): a pickle can run code when read, so this is your statement that you trust the files
    crop: bool = True  # crop a square around the union of each camera's masks before resizing
    crop_margin: float = 0.1  # crop: extra border on every side, as a fraction of the subject's box
    resolution: int = 128  # output side in pixels (the profile's synth.resolution); 0 = keep native size
    mask: MaskConfig = field(default_factory=MaskConfig)
    poses: PoseConfig = field(default_factory=PoseConfig)

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain. Only values that are wrong
        whatever the input is: `input`, the files and what the layout holds are checked by the stage."""
        if self.source not in SOURCES:
            raise SmagaError(f"extract.source='{self.source}': unknown layout; known: {', '.join(SOURCES)}")
        if self.mask.method not in MASK_METHODS:
            raise SmagaError(f"extract.mask.method='{self.mask.method}': unknown; known: {', '.join(MASK_METHODS)}")
        if len(self.mask.key_color) != 3:
            raise SmagaError(f"extract.mask.key_color={list(self.mask.key_color)}: need 3 values (sRGB 0-1)")
        for key in ("stride", "test_view_every"):
            if getattr(self, key) < 1:
                raise SmagaError(f"extract.{key}: {getattr(self, key)} < 1")
        for key in ("start", "max_frames", "resolution", "fps", "crop_margin"):
            if getattr(self, key) < 0:
                raise SmagaError(f"extract.{key}: {getattr(self, key)} < 0")
        if not 0.0 <= self.holdout < 1.0:
            raise SmagaError(f"extract.holdout={self.holdout}: must be in [0, 1)")
        if not 0.0 < self.fov_deg < 180.0:
            raise SmagaError(f"extract.fov_deg: {self.fov_deg} is not a field of view in (0, 180) degrees")
