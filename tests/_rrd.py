"""An .rrd file read back with Rerun's own reader (``rerun.chunk.RrdReader``): the data
entities with their components and row counts, and the stored blueprint's tabs and views."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rerun.chunk import RrdReader


@dataclass
class View:
    cls: str
    name: str
    origin: str
    contents: list[str] = field(default_factory=list)
    tab: str = ""


@dataclass
class Rrd:
    components: dict[str, dict[str, list]]  # entity -> component -> values (all rows)
    rows: dict[str, int]  # entity -> rows on a timeline (static rows not counted)
    views: list[View]
    tabs: list[str]  # the root container's children (tab names), in order
    active_tab: str | None
    panels: dict[str, int]  # panel path -> PanelState (1 hidden, 2 collapsed, 3 expanded)

    def labels(self, entity: str) -> list[str]:
        """The Points2D labels of an entity."""
        return [x for v in self.components.get(entity, {}).get("Points2D:labels", [])
                for x in (v or [])]

    def text(self, entity: str) -> str:
        """A TextDocument's text."""
        return self.components[entity]["TextDocument:text"][0][0]


def read(path: str | Path) -> Rrd:
    """Read the recording and its default blueprint."""
    r = RrdReader(path)
    (store,) = r.recordings()
    comps: dict[str, dict[str, list]] = {}
    rows: dict[str, int] = {}
    for ch in r.stream(store=store):
        rb = ch.to_record_batch()
        ent = comps.setdefault(ch.entity_path, {})
        for name in rb.schema.names:
            if ":" in name:
                ent.setdefault(name, []).extend(rb.column(name).to_pylist())
        if not ch.is_static:
            rows[ch.entity_path] = rows.get(ch.entity_path, 0) + ch.num_rows
    bp: dict[str, dict[str, list]] = {}
    for b in r.blueprints():
        for ch in r.stream(store=b):
            rb = ch.to_record_batch()
            base = "/".join(ch.entity_path.split("/")[:3])  # /view/<id> or /container/<id>
            ent = bp.setdefault(base, {})
            for name in rb.schema.names:
                if ":" in name:
                    ent[name] = rb.column(name).to_pylist()[-1]
    return Rrd(comps, rows, *_blueprint(bp))


def _blueprint(bp: dict[str, dict]) -> tuple[list[View], list[str], str | None, dict[str, int]]:
    views = {path.strip("/"): View(e["ViewBlueprint:class_identifier"][0],
                                   (e.get("ViewBlueprint:display_name") or [""])[0],
                                   e["ViewBlueprint:space_origin"][0],
                                   e.get("ViewContents:query") or [])
             for path, e in bp.items() if "ViewBlueprint:class_identifier" in e}
    containers = {p.strip("/"): e for p, e in bp.items() if "ContainerBlueprint:contents" in e}
    root_id = bytes(bp["/viewport"]["ViewportBlueprint:root_container"][0])
    import uuid

    root = containers[f"container/{uuid.UUID(bytes=root_id)}"]

    def name_of(child: str) -> str:
        c = containers.get(child)
        return (c.get("ContainerBlueprint:display_name") or [""])[0] if c else views[child].name

    def walk(child: str, tab: str) -> None:
        if child in views:
            views[child].tab = tab
            return
        for sub in containers[child]["ContainerBlueprint:contents"]:
            walk(sub, tab)

    tabs = []
    for child in root["ContainerBlueprint:contents"]:
        tabs.append(name_of(child))
        walk(child, tabs[-1])
    active = (root.get("ContainerBlueprint:active_tab") or [None])[0]
    panels = {p.strip("/"): e["PanelBlueprint:state"][0] for p, e in bp.items()
              if "PanelBlueprint:state" in e}
    if "/time_panel" in bp:
        panels["time_panel"] = bp["/time_panel"]["TimePanelBlueprint:state"][0]
    return list(views.values()), tabs, name_of(active) if active else None, panels
