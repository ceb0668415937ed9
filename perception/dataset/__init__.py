"""Dataset files: the twin's label format, its folder layout, and VMRD / Cornell readers and writers."""

from perception.dataset.labels import ObjectLabel, SceneLabel
from perception.dataset.layout import DatasetIndex, ScenePaths

__all__ = ["DatasetIndex", "ObjectLabel", "SceneLabel", "ScenePaths"]
