"""The paper study: *Effectiveness Analysis of Spin Motion in Reducing Dispersion of Sounding
Rocket Flight due to Thrust Misalignment* — its rocket (``rocket``), its published numbers
(``published``), the study and its report (``report``: ``rocketjax reproduce``)."""
