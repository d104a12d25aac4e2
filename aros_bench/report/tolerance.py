"""The objective tolerance that regress and compare share: two objectives differ when
|f_b − f_a| > ABS_TOL + REL_TOL · |f_a|. Apart from report/regress.py, so that compare loads without
pandas."""

ABS_TOL = 1e-6
REL_TOL = 1e-4
