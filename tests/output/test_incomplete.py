"""A snapshot cut short by a dying solver is moved out of the series, whole ones stay."""

from __future__ import annotations

import numpy as np

from orchestrator.output.incomplete import aside_note, contact_dump_complete, set_aside_incomplete, vtk_xml_complete
from orchestrator.output.particles import ParticleFrame, particle_files, read_particles, write_particles


def frame(n: int = 50) -> ParticleFrame:
    rng = np.random.default_rng(1)
    vec = lambda: rng.normal(size=(n, 3))  # noqa: E731
    return ParticleFrame(step=0, id=np.arange(1, n + 1), position_m=vec(), velocity_m_s=vec(), force_n=vec(),
                         angular_velocity_rad_s=vec(), radius_m=np.full(n, 1e-4), mass_kg=np.full(n, 1e-8))


def contact_dump(n_header: int, n_rows: int) -> str:
    head = ["ITEM: TIMESTEP", "300", "ITEM: NUMBER OF ENTRIES", str(n_header), "ITEM: BOX BOUNDS pp ff pp",
            "0 1", "0 1", "0 1", "ITEM: ENTRIES " + " ".join(f"c_contacts[{i}]" for i in range(1, 13))]
    return "\n".join(head + [" ".join(["1"] * 12)] * n_rows) + "\n"


def test_truncated_snapshots_are_set_aside(tmp_path):
    post = tmp_path / "post"
    for step in (0, 100, 200):
        write_particles(post / f"particles_{step}.vtp", frame())
    whole = (post / "particles_200.vtp").read_bytes()
    (post / "particles_200.vtp").write_bytes(whole[: len(whole) * 2 // 3])  # killed while writing
    (post / "contacts_100.txt").write_text(contact_dump(3, 3))
    (post / "contacts_200.txt").write_text(contact_dump(3, 1))
    assert vtk_xml_complete(post / "particles_100.vtp") and not vtk_xml_complete(post / "particles_200.vtp")
    assert contact_dump_complete(post / "contacts_100.txt") and not contact_dump_complete(post / "contacts_200.txt")

    moved = set_aside_incomplete(tmp_path)

    assert moved == ["post/incomplete/particles_200.vtp", "post/incomplete/contacts_200.txt"]
    assert [s for s, _ in particle_files(tmp_path)] == [0, 100]
    for _, path in particle_files(tmp_path):
        assert read_particles(path).count == 50
    assert (post / "incomplete" / "particles_200.vtp").stat().st_size == len(whole) * 2 // 3  # kept, not deleted
    assert (post / "contacts_100.txt").exists()
    assert "2 snapshot(s)" in aside_note(moved) and "particles_200.vtp" in aside_note(moved)


def test_whole_run_is_left_alone(tmp_path):
    for step in (0, 100):
        write_particles(tmp_path / "post" / f"particles_{step}.vtp", frame())
    (tmp_path / "post" / "contacts_100.txt").write_text(contact_dump(0, 0))
    assert set_aside_incomplete(tmp_path) == []
    assert aside_note([]) == ""
    assert not (tmp_path / "post" / "incomplete").exists()
    assert set_aside_incomplete(tmp_path / "nowhere") == []


def test_contact_dump_cut_inside_its_last_row(tmp_path):
    text = contact_dump(2, 2)
    path = tmp_path / "contacts_5.txt"
    path.write_text(text[: len(text) - 8])  # the header's count of rows holds, the last row is short
    assert not contact_dump_complete(path)
