"""The name of every file sedtrack reads or writes, each defined once (docs/files.md).

An *experiment folder* holds :data:`EXPERIMENT_FILE` and one video per camera (and, when
``sedtrack simulate`` made it, :data:`TRUTH_FILE` and :data:`TRUTH_FRAMES_FILE`).  Its
outputs go to the folder's :data:`OUTPUT_NAME` subfolder or to ``OUT/<folder name>/``.
"""

#: What a lab knows of one experiment (:mod:`sedtrack.files.experiment`).
EXPERIMENT_FILE = "experiment.toml"
#: The exact pair table of a synthetic experiment (:mod:`sedtrack.scenes.simulate`).
TRUTH_FILE = "truth.csv"
#: The true instant of every frame and field of a synthetic experiment.
TRUTH_FRAMES_FILE = "truth_frames.csv"
#: The model parameters a synthetic experiment was made with (β0, μf, ξL, ΦL…; degrees).
TRUTH_VALUES_FILE = "truth.json"
#: The model-fit settings ``sedtrack run ROOT`` reads from ROOT (:mod:`sedtrack.fits.settings`).
FIT_FILE = "fit.toml"
#: A calibration folder's description (:mod:`sedtrack.files.calibration`).
CALIBRATION_TOML = "calibration.toml"
#: The calibrated cameras ``sedtrack calibrate`` writes into a calibration folder.
CAMERAS_FILE = "cameras.toml"
#: The calibration folder ``sedtrack simulate`` draws into an experiment folder when the
#: scene has a [calibration] table (:mod:`sedtrack.scenes.target_views`).
CALIBRATION_FOLDER = "calibration"
#: The report of a calibration, beside its camera file.
CALIBRATION_REPORT = "calibration.html"

#: The output folder inside an experiment folder.
OUTPUT_NAME = "sedtrack"

#: In every output folder: the record of the files sedtrack wrote there, each with its
#: hash; only those are ever replaced or removed (:mod:`sedtrack.files.outputs`).
MANIFEST_FILE = ".sedtrack-manifest.json"
#: In every output folder while a run writes it: the holder's pid, host and command.
LOCK_FILE = ".sedtrack.lock"
#: The name of a step's staging folder inside its output folder starts with this.
STAGING_PREFIX = ".sedtrack-partial-"

#: Tracking's tracks table (schema TRACKS; :mod:`sedtrack.tracking.run`).
TRACKS_TABLE = "tracks.csv"
#: Tracking's pair table (schema PAIR), for two spheres.
PAIR_TABLE = "pair.csv"
#: Tracking's summary: time offset, identities, radius check, flag counts.
TRACK_SUMMARY = "track.json"
#: The stamp of ``sedtrack track`` (its inputs' hashes, settings and outputs' hashes).
TRACK_STAMP = "track.stamp"
#: Spheres' centres in the world through a calibration (schema POSITIONS;
#: :mod:`sedtrack.calibration.positions`), when experiment.toml names one.
POSITIONS_TABLE = "positions.csv"


def overlay_video(camera: str) -> str:
    """The annotated video of one camera (``sedtrack track --overlay``)."""
    return f"overlay_{camera}.mp4"


#: The pair step's record of every fit (:func:`sedtrack.fits.records.fit_record`).
FITS_FILE = "fits.json"
#: The estimates of δ0/a of a sphere–plane fall, eq. (3.1) (:mod:`sedtrack.estimators.results`).
ROUGHNESS_FILE = "roughness.json"
#: The estimates of ξ0 of an inverted pair, eq. (3.2).
SEPARATION_FILE = "separation.json"

#: The key of a step's summary that fails its folder (or the batch step) with a reason
#: while keeping everything it wrote: a fit the settings asked for that failed
#: (:mod:`sedtrack.pipeline.steps`, :func:`sedtrack.pipeline.batch.run_batch`).
FAILED_KEY = "step failed"

#: A member step's summary, written by the batch runner into its output folder.
SUMMARY_FILE = "summary.json"
#: A member step's stamp (its inputs' hashes, settings, the sedtrack version, its outputs'
#: hashes).
STAMP_FILE = "stamp.json"
#: The per-experiment report, in each member's output folder.
EXPERIMENT_REPORT = "report.html"
#: The report of ``sedtrack compare`` (beside the pair table by default).
COMPARE_REPORT = "compare.html"

#: The batch's summary table, one row per member, in the batch folder (``OUT`` or
#: ``ROOT/sedtrack``).
BATCH_SUMMARY_CSV = "batch-summary.csv"
#: The batch step's summary (fit (c) among it).
BATCH_SUMMARY_JSON = "batch.json"
#: The batch step's stamp.
BATCH_STAMP = "batch-stamp.json"
#: The batch report.
BATCH_REPORT = "batch-report.html"
