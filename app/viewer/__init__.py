"""The web design explorer's viewer: viser scene, GUI controls and the shared live design.

Public surface: :class:`SharedDesign` (the one design every browser and the HTTP API see) and
:class:`Explorer` (builds the scene and GUI on a viser server and follows a SharedDesign).
"""

from .explorer import Explorer
from .state import SharedDesign

__all__ = ["Explorer", "SharedDesign"]
