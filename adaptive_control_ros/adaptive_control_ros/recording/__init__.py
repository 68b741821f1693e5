"""Recording and analysis: the bag recorder, the bag reader, the analysis, the parameter client."""
