"""The perception package's error: bad input to the processing library.

`PerceptionError` sits under the project's base error (`scenes.exceptions.LolaError`) so the
command line reports it in one line, like the other packages' errors. A wrong array shape
passed between the package's own functions is also reported with it: the library's callers
(issue 17's episode, the tests, the benchmark) hand it arrays from outside.
"""

from __future__ import annotations

from scenes.exceptions import LolaError


class PerceptionError(LolaError, ValueError):
    """A depth image, point cloud, camera pose or parameter the library cannot use; the
    message names the problem and the valid alternatives."""
