from vfdrake.config.controller import *  # noqa: F401,F403  (temporary during the move)
from vfdrake.config.controller import gain_vector  # noqa: F401
