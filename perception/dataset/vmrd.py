"""VMRD-style files: one VOC-layout XML per image (objects, index, father, children) and one
grasp file per image (4 corners + object index per line).

THE father/children convention of this project (the one place it is stated):

    `father`   of object i lists the objects i rests ON   (its supports),
    `children` of object i lists the objects resting ON i.

So, with A[i][j] = 1 when object i rests on object j (perception.dataset.labels.SceneLabel):
    j ∈ father(i)   ⇔ A[i][j] = 1,      j ∈ children(i) ⇔ A[j][i] = 1.
Numbers inside `<num>` are object `<index>` values (1-based node ids), not list positions.
(Public VMRD code does not document which way "father" points; this is our choice.)

Boxes: `<bndbox>` holds VOC's 1-based inclusive pixel coordinates. Inside the project boxes are
0-based with x2/y2 exclusive, so  xmin = x1 + 1, ymin = y1 + 1, xmax = x2, ymax = y2  (a box
covering pixels 0..9 is x1 = 0, x2 = 10 here and xmin = 1, xmax = 10 in the file). Integral
values are written as integers, others with 3 decimals; readers accept either.

Grasp files: `x1 y1 x2 y2 x3 y3 x4 y4 object-index` per line, corners in the order of
perception.grasp_convert (edge 0→1 along the closing axis); extra trailing tokens are ignored.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from perception.dataset.labels import SceneLabel
from perception.grasp_convert import format_vmrd_grasp_line, parse_vmrd_grasp_line, rect_from_list
from perception.types import GraspRect

__all__ = [
    "VmrdAnnotation",
    "VmrdObject",
    "read_vmrd_grasps",
    "read_vmrd_xml",
    "write_vmrd_grasps",
    "write_vmrd_xml",
]


@dataclass
class VmrdObject:
    index: int  # 1-based node id
    name: str
    box_xyxy: tuple[float, float, float, float]  # 0-based, x2/y2 exclusive
    fathers: list[int] = field(default_factory=list)  # indices of the objects this one rests on
    children: list[int] = field(default_factory=list)  # indices of the objects resting on this one


@dataclass
class VmrdAnnotation:
    filename: str
    width: int
    height: int
    objects: list[VmrdObject]

    def adjacency(self) -> np.ndarray:
        """A (n, n) int64 in object order: A[i][j] = 1 when object i rests on object j.

        Both lists are honoured (j ∈ fathers(i) or i ∈ children(j)), so a file that states a
        relation on only one side still yields it.
        """
        pos = {o.index: k for k, o in enumerate(self.objects)}
        a = np.zeros((len(self.objects), len(self.objects)), dtype=np.int64)
        for i, o in enumerate(self.objects):
            for j in o.fathers:
                a[i, pos[j]] = 1
            for j in o.children:
                a[pos[j], i] = 1
        return a


def _num(v: float) -> str:
    v = float(v)
    return str(int(round(v))) if abs(v - round(v)) < 1e-9 else f"{v:.3f}"


def _sub(parent: ET.Element, tag: str, text: str | None = None) -> ET.Element:
    e = ET.SubElement(parent, tag)
    if text is not None:
        e.text = text
    return e


def write_vmrd_xml(path: str | Path, label: SceneLabel, image_filename: str) -> None:
    """Write the scene's objects and stacking relations as one VMRD/VOC XML file."""
    a = label.adjacency_array()
    ids = [o.index for o in label.objects]
    if len(set(ids)) != len(ids):
        raise ValueError(f"scene {label.scene_id}: object indices must be unique, got {ids}")
    root = ET.Element("annotation")
    _sub(root, "folder", "VMRD")
    _sub(root, "filename", image_filename)
    size = _sub(root, "size")
    _sub(size, "width", str(int(label.width)))
    _sub(size, "height", str(int(label.height)))
    _sub(size, "depth", "3")
    for i, o in enumerate(label.objects):
        obj = _sub(root, "object")
        _sub(obj, "name", o.category)
        _sub(obj, "pose", "Unspecified")
        _sub(obj, "truncated", "0")
        _sub(obj, "difficult", "0")
        x1, y1, x2, y2 = o.box_xyxy
        box = _sub(obj, "bndbox")
        _sub(box, "xmin", _num(x1 + 1))
        _sub(box, "ymin", _num(y1 + 1))
        _sub(box, "xmax", _num(x2))
        _sub(box, "ymax", _num(y2))
        _sub(obj, "index", str(int(o.index)))
        father = _sub(obj, "father")
        for j in np.flatnonzero(a[i]):
            _sub(father, "num", str(ids[j]))
        children = _sub(obj, "children")
        for j in np.flatnonzero(a[:, i]):
            _sub(children, "num", str(ids[j]))
    ET.indent(root, space="\t")
    Path(path).write_text(ET.tostring(root, encoding="unicode") + "\n")


def _text(path: Path, elem: ET.Element, tag: str, where: str) -> str:
    child = elem.find(tag)
    if child is None or child.text is None or not child.text.strip():
        raise ValueError(f"{path}: {where}: missing <{tag}>")
    return child.text.strip()


def _number(path: Path, elem: ET.Element, tag: str, where: str, kind: type = float) -> float:
    text = _text(path, elem, tag, where)
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{path}: {where}: <{tag}> must be a number, got {text!r}") from None
    if kind is int:
        if v != int(v):
            raise ValueError(f"{path}: {where}: <{tag}> must be an integer, got {text!r}")
        return int(v)
    return v


def _nums(path: Path, elem: ET.Element, tag: str, where: str) -> list[int]:
    holder = elem.find(tag)
    if holder is None:
        return []
    out = []
    for n in holder.findall("num"):
        text = (n.text or "").strip()
        try:
            out.append(int(text))
        except ValueError:
            raise ValueError(f"{path}: {where}: <{tag}><num> must be an object index, got {text!r}") from None
    return out


def read_vmrd_xml(path: str | Path) -> VmrdAnnotation:
    """Read one VMRD/VOC XML file; malformed content raises ValueError naming the file and field."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as e:
        raise ValueError(f"{path}: cannot read ({e.strerror})") from e
    except ET.ParseError as e:
        raise ValueError(f"{path}: not XML ({e})") from e
    if root.tag != "annotation":
        raise ValueError(f"{path}: root element is <{root.tag}>, expected <annotation>")
    filename = (root.findtext("filename") or "").strip()
    size = root.find("size")
    if size is None:
        raise ValueError(f"{path}: missing <size>")
    width = _number(path, size, "width", "size", int)
    height = _number(path, size, "height", "size", int)
    objects = []
    for k, obj in enumerate(root.findall("object"), start=1):
        where = f"object {k}"
        name = _text(path, obj, "name", where)
        box = obj.find("bndbox")
        if box is None:
            raise ValueError(f"{path}: {where}: missing <bndbox>")
        xmin, ymin, xmax, ymax = (_number(path, box, t, f"{where} bndbox") for t in ("xmin", "ymin", "xmax", "ymax"))
        if xmax < xmin or ymax < ymin:
            raise ValueError(f"{path}: {where}: <bndbox> has xmax < xmin or ymax < ymin")
        index = _number(path, obj, "index", where, int)
        objects.append(
            VmrdObject(
                index=index,
                name=name,
                box_xyxy=(xmin - 1.0, ymin - 1.0, xmax, ymax),
                fathers=_nums(path, obj, "father", where),
                children=_nums(path, obj, "children", where),
            )
        )
    known = [o.index for o in objects]
    if len(set(known)) != len(known):
        raise ValueError(f"{path}: <index> values must be unique, got {known}")
    for k, o in enumerate(objects, start=1):
        for tag, refs in (("father", o.fathers), ("children", o.children)):
            for j in refs:
                if j not in known or j == o.index:
                    raise ValueError(f"{path}: object {k}: <{tag}> names index {j}, which is not another object")
    return VmrdAnnotation(filename=filename, width=width, height=height, objects=objects)


def write_vmrd_grasps(path: str | Path, label: SceneLabel) -> None:
    """One line per grasp rectangle of every object: 8 corner coordinates and the object index."""
    lines = []
    for o in label.objects:
        for g in o.grasps:
            lines.append(format_vmrd_grasp_line(rect_from_list(g), o.index))
    Path(path).write_text("".join(line + "\n" for line in lines))


def read_vmrd_grasps(path: str | Path) -> list[tuple[GraspRect, int]]:
    """(rect, object index) per non-blank line; malformed lines raise ValueError naming file:line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"{path}: cannot read ({e.strerror})") from e
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a text file ({e.reason})") from e
    out = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if line.strip():
            out.append(parse_vmrd_grasp_line(line, where=f"{path}:{lineno}"))
    return out
