"""hmp.experiments: the stage protocol, run directories, metrics, checkpoints and executors (DESIGN §6)."""

from .methods import METHODS
from .profile import Profile, ProfileError, Stage, available_profiles, load_profile
from .rundir import RunDirError
from .runner import run_one

__all__ = ["METHODS", "Profile", "ProfileError", "RunDirError", "Stage", "available_profiles", "load_profile",
           "run_one"]
