"""The benchmarks' scenes: a scene with sections replaced, and the seed-sized bed."""

from __future__ import annotations

from ..scene import Scene, scene_from_dict


def with_sections(scene: Scene, **sections) -> Scene:
    """The scene with each named section updated by a dict of fields, or removed (None)."""
    data = scene.model_dump(mode="json")
    for key, value in sections.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = {**(data.get(key) or {}), **value}
    return scene_from_dict(data)


def seed_sized(scene: Scene) -> Scene:
    """The seed's bed: 11,000 particles in 0.15 m x 0.35 m."""
    data = scene.model_dump(mode="json")
    data["name"] = "seed-size-bench"
    data["domain"].update(length_x_m=0.15, height_y_m=0.35)
    data["particles"].update(count=11000, fill_y_max_m=0.012)
    data["gas"]["mesh"].update(cells_x=30, cells_y=70)
    return scene_from_dict(data)
