"""What the sweeps share: resumable, parallel trials into one CSV (`sweep`, process pool or Ray) and the
statistics of their outcomes (`stats`: Wilson intervals, P(fall) = 0.5 heights, Fisher's test)."""
