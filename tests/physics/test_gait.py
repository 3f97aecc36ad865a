"""The Fig. 9c gait: the voltage table of the paper, reverse, phase split, checks."""

import pytest

from bistable_robot.physics.gait import Gait, Voltages


def test_forward_gait_is_the_table_of_fig_9c():
    gait = Gait(frequency_hz=1.0, actuator_voltage_v=4000.0, pad_voltage_v=2500.0, actuator_delay_s=0.0)
    # 0 .. T/2: Sector II and the outer pads on; T/2 .. T: Sector I and the middle pad on.
    assert gait(0.1) == Voltages(sector_i=0.0, sector_ii=4000.0, outer_pads=2500.0, middle_pad=0.0)
    assert gait(0.6) == Voltages(sector_i=4000.0, sector_ii=0.0, outer_pads=0.0, middle_pad=2500.0)
    assert gait(1.1) == gait(0.1)  # periodic


def test_reverse_swaps_the_pads_only():
    forward, backward = Gait(frequency_hz=2.0), Gait(frequency_hz=2.0, reverse=True)
    for t in (0.05, 0.3):
        f, b = forward(t), backward(t)
        assert (f.sector_i, f.sector_ii) == (b.sector_i, b.sector_ii)
        assert (f.outer_pads, f.middle_pad) == (b.middle_pad, b.outer_pads)


def test_phase_split_moves_the_switch():
    gait = Gait(frequency_hz=0.5, phase_split=0.25)  # T = 2 s, pads switch at 0.5 s
    assert gait(0.49).outer_pads > 0.0 and gait(0.51).middle_pad > 0.0
    assert gait.actuator_delay_s == 0.0  # Fig. 9c: the sectors switch with the pads
    assert gait(0.49).sector_ii > 0.0 and gait(0.51).sector_i > 0.0
    assert gait.phase(3.0) == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"frequency_hz": 0.0}, "frequency_hz"),
        ({"frequency_hz": float("inf")}, "frequency_hz"),
        ({"frequency_hz": 1.0, "phase_split": 1.0}, "phase_split"),
        ({"frequency_hz": 1.0, "pad_voltage_v": -1.0}, "pad_voltage_v"),
    ],
)
def test_bad_gait_parameters_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Gait(**kwargs)


def test_negative_time_is_refused():
    with pytest.raises(ValueError, match="time_s"):
        Gait(frequency_hz=1.0)(-0.1)


def test_actuator_delay_shifts_only_the_sectors():
    gait = Gait(frequency_hz=1.0, actuator_delay_s=0.1)
    assert gait(0.05) == Voltages(0.0, 0.0, 2500.0, 0.0)  # before the delay: sectors off
    assert gait(0.55) == Voltages(0.0, 4000.0, 0.0, 2500.0)  # pads switched, sectors not yet
    assert gait(0.65) == Voltages(4000.0, 0.0, 0.0, 2500.0)
    with pytest.raises(ValueError, match="actuator_delay_s"):
        Gait(frequency_hz=1.0, actuator_delay_s=0.5)  # must be shorter than the shorter step
