"""What every study shares: scenario files and drive profiles, the FMUs to run, staged
output folders, signal analysis."""
