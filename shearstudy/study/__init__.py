"""The end-to-end study of Saitoh & Hayakawa (2007): DEM ensembles -> measured quantities (``dem``),
theory and hydrodynamics against them (``compare``), one function per figure (``figures``), and the
driver that runs it all into a folder (``pipeline``).  Nothing below this package imports it."""
