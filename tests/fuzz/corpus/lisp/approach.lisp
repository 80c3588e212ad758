(e1 (("InFrontOf(wubble,box1)" 0 12) ("Towards(wubble,box1)" 3 12) ("Collision(wubble,box1)" 11 14)))
(e2 (("InBackOf(wubble,wall4)" 11 468) ("Motion(wubble,)" 126 172) ("SurfaceMotion(wubble,)" 126 172)))
