"""Reports: tables (:mod:`.tables`) and figures (:mod:`.figures`) from run records.
Data in, text or PNG out: nothing here runs the model."""
