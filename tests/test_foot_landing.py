"""tools.foot_landing --ticks: the swing ankle from the gait's targets, the servo setpoints, the encoders and MuJoCo."""

from tools import foot_landing


def test_ticks_show_where_the_swing_ankle_lags(capsys):
    assert foot_landing.main(["--robot", "cycloid_like", "--goal", "backward", "--seed", "1", "--seconds", "1.3",
                              "--ticks", "1.0:1.3"]) == 0
    rows = [line.split("|") for line in capsys.readouterr().out.splitlines() if line.count("|") == 3]
    ticks = [r for r in rows if r[0].split() and r[0].split()[0][0].isdigit()]
    assert len(ticks) >= 25
    for r in ticks:
        target, setpoint, encoders, true = (float(v) for v in r[1].split())
        # the encoders' closed-form ankle is where MuJoCo has the foot (the sole is rigid on the ankle)
        assert abs(encoders - true) < 3.0, r
        assert abs(setpoint - target) < 15.0, r  # the speed ramp trails the target (13 mm at most seen), no more
