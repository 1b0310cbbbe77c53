"""Every packed vector's layout: regions that do not overlap and fit their vector.

The kernels index flat ``float64`` arrays by offsets taken from ``rotorlab.layout`` (the
shared vectors), ``rotorlab.group`` (the rows of a group array) and each plug-in's own
``Layout`` (controllers from ``CM_OWN0``, references from ``RP_OWN0``, disturbances at the
offsets the registry assigns in ``NDP`` and ``NDS``). The kernels do no bounds checking, so
a region that overlaps another or runs past its vector silently reads or writes someone
else's numbers. Each check here is a function returning a list of problems, so that the
subprocess of ``tests/test_extending.py`` can run the same checks with the example plug-ins
registered, and the last tests show on made-up layouts that the checks do fail.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np
import pytest

from rotorlab import group
from rotorlab import layout as L
from rotorlab.control.base import CONTROLLERS
from rotorlab.disturbances.base import DISTURBANCES
from rotorlab.references.base import REFERENCES

# ----------------------------------------------------------------------------- checks


def layout_problems(lay: L.Layout, lo: int | None = None, hi: int | None = None) -> list[str]:
    """What is wrong with ``lay``: a region before ``lo`` (default: the layout's ``start``)
    or past ``hi`` (default: its ``capacity``, if any), two regions sharing a slot, a region
    whose slot names are not one per slot, or a repeated slot name."""
    lo = lay.start if lo is None else lo
    hi = lay.capacity if hi is None else hi
    out = []
    regions = sorted(lay.regions.values(), key=lambda r: (r.start, r.stop))
    for r in regions:
        if r.size < 0:
            out.append(f"{lay.name}.{r.name}: negative size {r.size}")
        if r.start < lo:
            out.append(f"{lay.name}.{r.name}: starts at {r.start}, before {lo}")
        if hi is not None and r.stop > hi:
            out.append(f"{lay.name}.{r.name}: ends at {r.stop}, past {hi}")
        if r.names and len(r.names) != r.size:
            out.append(f"{lay.name}.{r.name}: {len(r.names)} names for {r.size} slots")
    for a, b in zip(regions, regions[1:]):
        if b.start < a.stop:
            out.append(f"{lay.name}: {a.name} [{a.start}, {a.stop}) and {b.name} "
                       f"[{b.start}, {b.stop}) overlap")
    names = lay.slot_names()
    if len(set(names)) != len(names):
        out.append(f"{lay.name}: repeated slot names")
    return out


def runs_problems(what: str, runs: Iterable[tuple[str, int, int]], hi: int) -> list[str]:
    """Runs ``(name, start, size)`` of one vector of ``hi`` slots that start before 0, end
    past ``hi`` or share a slot."""
    out = []
    runs = sorted(runs, key=lambda r: (r[1], r[1] + r[2]))
    for name, start, size in runs:
        if start < 0 or start + size > hi:
            out.append(f"{what}: {name} [{start}, {start + size}) is not within [0, {hi})")
    for (a, sa, na), (b, sb, nb) in zip(runs, runs[1:]):
        if sb < sa + na:
            out.append(f"{what}: {a} [{sa}, {sa + na}) and {b} [{sb}, {sb + nb}) overlap")
    return out


def controller_problems(spec) -> list[str]:  # type: ignore[no-untyped-def]
    """A controller's own slots within ``[CM_OWN0, NC)``, its state within ``[0, NCS)``,
    ``NAUX`` distinct diagnostics names."""
    out = layout_problems(spec.slots, L.CM_OWN0, L.NC)
    if spec.state is not None:
        out += layout_problems(spec.state, 0, L.NCS)
    if len(spec.aux_names) != L.NAUX or len(set(spec.aux_names)) != L.NAUX:
        out.append(f"controller {spec.name}: aux_names {spec.aux_names} are not {L.NAUX} "
                   "distinct names")
    return out


def reference_problems(spec) -> list[str]:  # type: ignore[no-untyped-def]
    """A reference's own slots within ``[RP_OWN0, NRP)``."""
    return layout_problems(spec.slots, L.RP_OWN0, L.NRP)


def disturbance_problems(specs) -> list[str]:  # type: ignore[no-untyped-def]
    """Every disturbance's parameters at its offset in ``[0, NDP_PLUGINS)`` (the sensors'
    slots follow) and its state in ``[0, NDS)``, none sharing a slot with another's, each starting with ``active``."""
    specs = list(specs)
    out = []
    for s in specs:
        out += layout_problems(s.slots, 0, None)
        if s.state is not None:
            out += layout_problems(s.state, 0, None)
        active = s.slots.regions.get("active")
        if active is None or (active.start, active.size) != (0, 1):
            out.append(f"disturbance {s.name}: slot 0 is not the 'active' flag")
        if s.offset < 0:
            out.append(f"disturbance {s.name}: no offset assigned")
    out += runs_problems("disturbance parameters",
                         [(s.name, s.offset, s.slots.size) for s in specs],
                         L.NDP_PLUGINS)
    out += runs_problems("disturbance state",
                         [(s.name, s.state_offset, s.state.size) for s in specs
                          if s.state is not None and s.state.size], L.NDS)
    return out


def plugin_problems() -> list[str]:
    """Every problem of every registered plug-in's slots (what the subprocess of
    ``tests/test_extending.py`` asks with the example plug-ins registered)."""
    out = []
    for c in CONTROLLERS:
        out += controller_problems(c)
    for r in REFERENCES:
        out += reference_problems(r)
    return out + disturbance_problems(DISTURBANCES)


# ----------------------------------------------------------------------------- shared layouts

SHARED = list(L.ALL_LAYOUTS) + [group.GROUP]


@pytest.mark.parametrize("lay", SHARED, ids=[x.name for x in SHARED])
def test_shared_layout_regions_do_not_overlap_and_fit(lay):
    assert layout_problems(lay) == []
    assert lay.regions, "a layout with no regions"


def test_fixed_size_vectors_have_their_declared_capacity():
    # the vectors whose length is fixed (plug-ins fill them) declare it, so that add checks
    assert (L.REF_PARAMS.capacity, L.CONTROLLER.capacity) == (L.NRP, L.NC)
    assert L.RP_OWN0 == L.REF_PARAMS.size <= L.NRP
    assert L.CM_OWN0 == L.CONTROLLER.size <= L.NC


def test_sizes_are_the_layouts_sizes():
    assert (L.NX, L.NU, L.NP, L.NR, L.NEXT, L.NSUM, L.NLIM) == (
        L.STATE.size, L.COMMAND.size, L.PARAMS.size, L.REFERENCE.size, L.EXTERNAL.size,
        L.SUMMARY.size, L.LIMITS.size)
    assert L.RIGID_END == L.STATE["rotor_speed"].start
    assert L.DERIVED0 == L.PARAMS["arm_cos"].start


@pytest.mark.parametrize("names, size", [
    (L.STATE_NAMES, L.NX), (L.COMMAND_NAMES, L.NU), (L.PARAM_NAMES, L.NP),
    (L.REFERENCE_NAMES, L.NR), (L.WRENCH_NAMES, 6)],
    ids=["STATE_NAMES", "COMMAND_NAMES", "PARAM_NAMES", "REFERENCE_NAMES", "WRENCH_NAMES"])
def test_every_name_list_names_each_slot_once(names, size):
    assert len(names) == size
    assert len(set(names)) == size
    assert all(isinstance(n, str) and n for n in names)


@pytest.mark.parametrize("lay", SHARED, ids=[x.name for x in SHARED])
def test_slot_names_cover_every_slot(lay):
    assert len(lay.slot_names()) == lay.size - lay.start


# ----------------------------------------------------------------------------- group rows

GROUP_VECTORS = {"state": L.NX, "command": L.NU, "params": L.NP, "controller": L.NC,
                 "controller_state": L.NCS, "reference_params": L.NRP, "reference": L.NR,
                 "aux": L.NAUX, "disturbance_params": L.NDP, "disturbance_state": L.NDS,
                 "external_wrench": L.NEXT, "summary": L.NSUM, "rk4_k1": L.NX,
                 "rk4_k2": L.NX, "rk4_k3": L.NX, "rk4_k4": L.NX, "rk4_stage_state": L.NX,
                 "rotor_action": group.NACTION}


@pytest.mark.parametrize("name, size", GROUP_VECTORS.items(), ids=list(GROUP_VECTORS))
def test_group_rows_hold_each_vector_whole(name, size):
    assert group.GROUP[name].size == size


def test_group_row_constants_are_region_starts():
    starts = {r.start for r in group.GROUP}
    consts = {k: v for k, v in vars(group).items() if k.startswith("G_") and k != "G_ROWS"}
    assert len(consts) >= 20
    assert {k: v for k, v in consts.items() if v not in starts} == {}
    assert group.G_ROWS == group.GROUP.size


def test_external_controller_input_fits_its_rows():
    """A controller outside the kernel writes its values and then a mode row (0 commands,
    1 a wrench) into ``G_CIN``: all of it must lie in the region, or the mode lands in the
    next region (the reference parameters: the base position's x)."""
    from rotorlab.control.external import IN_MODE
    from rotorlab.sim.external import Actuators, Wrench, command_rows

    size = group.GROUP["controller_input"].size
    assert IN_MODE < size
    for cmd in (Wrench(force=np.zeros(3), moment=np.zeros(3)),
                Actuators(rotor_speed=np.zeros(4)), np.zeros(L.NU)):
        assert command_rows(cmd, 1, True).shape[1] <= size


# ----------------------------------------------------------------------------- plug-ins


@pytest.mark.parametrize("spec", list(CONTROLLERS), ids=CONTROLLERS.names())
def test_controller_slots_lie_in_its_own_part_of_the_controller_vector(spec):
    assert spec.slots.start >= L.CM_OWN0
    assert controller_problems(spec) == []


@pytest.mark.parametrize("spec", list(REFERENCES), ids=REFERENCES.names())
def test_reference_slots_lie_in_its_own_part_of_the_reference_parameters(spec):
    assert spec.slots.start >= L.RP_OWN0
    assert reference_problems(spec) == []


def test_disturbances_get_disjoint_runs_of_the_disturbance_vectors():
    assert len(DISTURBANCES) >= 1
    assert disturbance_problems(DISTURBANCES) == []


def test_every_registered_plugin_is_checked():
    assert plugin_problems() == []


# ----------------------------------------------------------------------------- the checks fail


def test_layout_add_refuses_a_region_past_its_capacity():
    lay = L.Layout("made_up", start=2, capacity=6)
    assert lay.add("a", 3) == 2
    with pytest.raises(ValueError, match="past the vector's 6 slots"):
        lay.add("b", 2)
    assert lay.add("c", 1) == 5                     # the refused region took no slots
    with pytest.raises(ValueError, match="declared twice"):
        lay.add("a", 1)
    with pytest.raises(ValueError, match="names"):
        L.Layout("x").add("v", 2, names=("only_one",))


def test_each_check_fails_on_a_layout_that_breaks_it():
    lay = L.Layout("made_up", start=2, capacity=8)
    lay.add("a", 3)
    lay.add("b", 3)
    assert layout_problems(lay) == []
    # regions written past add's checks: one overlapping, one past the capacity, one early
    lay.regions["c"] = L.Region("c", 4, 2)
    lay.regions["d"] = L.Region("d", 7, 3)
    lay.regions["e"] = L.Region("e", 0, 1)
    problems = layout_problems(lay)
    assert any("overlap" in p for p in problems)
    assert any("past 8" in p for p in problems)
    assert any("before 2" in p for p in problems)
    assert layout_problems(lay, hi=100) != []
    assert runs_problems("v", [("p", 0, 4), ("q", 3, 2)], 10) != []
    assert runs_problems("v", [("p", 0, 4), ("q", 8, 3)], 10) != []
    assert runs_problems("v", [("p", 0, 4), ("q", 4, 6)], 10) == []


def test_registration_refuses_slots_outside_their_part():
    """The registries check what they can at registration (nothing is registered here:
    each spec below is refused before it is added)."""
    import dataclasses

    from rotorlab.control.base import register_controller
    from rotorlab.disturbances.base import own_slots, register_disturbance
    from rotorlab.references.base import register_reference

    before = (CONTROLLERS.names(), REFERENCES.names(), DISTURBANCES.names())
    lqr = CONTROLLERS.get("lqr")
    early = L.Layout("early", start=0, capacity=L.NC)
    early.add("k", 4)
    with pytest.raises(ValueError, match="slots must lie"):
        register_controller(dataclasses.replace(lqr, name="made_up", slots=early))
    with pytest.raises(ValueError, match="aux names"):
        register_controller(dataclasses.replace(lqr, name="made_up", aux_names=("a",)))
    circle = REFERENCES.get("circle")
    with pytest.raises(ValueError, match="slots must lie"):
        register_reference(dataclasses.replace(circle, name="made_up",
                                               slots=L.Layout("early", start=0)))
    wrench = DISTURBANCES.get("wrench")
    huge = own_slots("huge")
    huge.add("values", L.NDP)
    with pytest.raises(ValueError, match="no room"):
        register_disturbance(dataclasses.replace(wrench, name="made_up", slots=huge))
    no_flag = L.Layout("no_flag")
    no_flag.add("values", 2)
    with pytest.raises(ValueError, match="active"):
        register_disturbance(dataclasses.replace(wrench, name="made_up", slots=no_flag))
    assert (CONTROLLERS.names(), REFERENCES.names(), DISTURBANCES.names()) == before
