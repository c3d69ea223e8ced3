"""Missions as a vehicle receives them: the item model (`items`), the file formats other ground
stations read (`files`), building a mission from a checked path (`build`) and path files (`pathfile`).

The item model and the file formats are re-exported here, so `from gcs_planner import mission`
gives the whole vocabulary of a mission in one name.
"""

from .files import *  # noqa: F401,F403
from .files import __all__ as _files_all
from .items import *  # noqa: F401,F403
from .items import __all__ as _items_all

__all__ = [*_items_all, *_files_all]
