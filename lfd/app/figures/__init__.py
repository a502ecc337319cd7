"""The figures in the run directory: the paper's learning figures (:mod:`.learning`, :mod:`.quality`,
:mod:`.tasks`) and the preview's animation and background video (:mod:`.animation`, :mod:`.preview_video`)."""
