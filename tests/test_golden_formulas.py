"""Golden formula text: what an analyst reads in the Simulation sheet for a few columns."""
from __future__ import annotations

import pytest

from sheetsim.evaluator import model_of, n_rows
from sheetsim.expr import to_excel
from sheetsim.workbook import layout as L
from sheetsim.workbook.writer import _templates, summary_formula


@pytest.fixture(scope="module")
def printed(convertible):
    model = model_of(convertible)
    lay = L.Layout.plan(model, convertible, n_rows(convertible))
    names = L.FormulaNames(lay)
    first, later = _templates(model, names)
    cols = model.column_names()

    def formula(name, row=10, first_row=False):
        text = (first if first_row else later)[cols.index(name)]
        return text.format(r=row, p=row - 1)

    return model, lay, names, formula


GOLDEN = {
    "t": "=B10*dt",
    "step": "=B9+1",
    "x": "=C9+IW9*dt",
    "ez_x": "=-(M10*N10)",
    "pen_fl": "=BF10+r_free_f-Y10",
    "spring_fl": "=preload_f+k_s_f*H10+(k_e_f-k_s_f)*MIN(H10+d_e_f,0)+(k_t_f-k_s_f)*MAX(H10-d_t_f,0)",
    "damper_fl": "=IF(H10>d_t_f,c_t_f,c_n_f)*JB9",
    "tyre_fz_fl": "=IF(BG10<=0,0,IF(BG10<p_max_f,k_tyre_f*BG10,k_tyre_f*p_max_f+MAX(0,m_wheel_f*(BE10*Z10-AA10)/dt)))",
    "seg_fl": "=MIN(MATCH(MAX(W10,INDEX(ramp_profile_distance,1)),ramp_profile_distance,1),"
              "ROWS(ramp_profile_distance)-1)",
    "surface_fl": "=IF(BC10>0,INDEX(ramp_profile_height,BD10)+(W10-INDEX(ramp_profile_distance,BD10))*BE10,0)",
    "roll_acc": "=(II10*O10+IK10*N10)/I_roll_body",
    "exited": "=MAX(KA9,IF(JY10>ramp_length,1,0))",
    # extensions: the paper's expression is the IF's "off" branch, exactly
    "susp_fl": "=IF(arch_on>0,CE10+CF10+CG10,CE10+CF10)",
    "f_x_total": "=IF(OR(aero_on>0,rr_coefficient>0,arm_on>0,slide_on>0),DH10+EC10+(DK10+DL10+DM10+DN10)+(EN10+EW10)"
                 "+(FF10+FP10+FZ10+GJ10+GT10+HD10+HN10+HX10),DH10)",
    "aero_fx": "=IF(aero_on>0,-(EB10*DY10*IW9*ABS(IW9)),0)",
}


@pytest.mark.parametrize("column", sorted(GOLDEN))
def test_golden_formula(printed, column):
    *_, formula = printed
    assert formula(column) == GOLDEN[column]


def test_first_row_holds_the_initial_state(printed):
    *_, formula = printed
    assert formula("step", row=3, first_row=True) == "=0"
    assert formula("x", row=3, first_row=True) == "=x_start"
    assert formula("vx", row=3, first_row=True) == "=speed_ms"
    assert formula("t", row=3, first_row=True) == "=B3*dt"      # time from the step, never summed


def test_summary_and_derived_formulas(printed):
    model, lay, names, _ = printed
    items = {i.key: i for i in model.summary}
    assert summary_formula(items["ramp_exit_time_s"], lay) == \
        '=IFERROR(INDEX(Simulation!$A$3:$A$1503,MATCH(1,Simulation!$KA$3:$KA$1503,0)),"")'
    assert summary_formula(items["max_wheel_speed_m_s"], lay).startswith("=Simulation!$")
    derived = {d.name: to_excel(d.expr, names) for d in model.derived}
    assert derived["preload_f"] == "m_body*g*b_cg/wheelbase/2"
    assert derived["I_roll_body"] == "I_roll-2*m_wheel_f*(track_f/2)^2-2*m_wheel_r*(track_r/2)^2"
