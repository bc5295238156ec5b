# Instructions by stage, per frame, from a callgrind profile of ft-track (scripts/profile-tracking.sh):
# the inclusive costs of the stages' functions. Usage: callgrind-stages.py PROFILE FRAMES
import re, subprocess, sys
out_file, frames = sys.argv[1], int(sys.argv[2])
incl = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", out_file], capture_output=True, text=True).stdout
callers = subprocess.run(["callgrind_annotate", "--tree=caller", "--inclusive=yes", "--threshold=100", out_file], capture_output=True, text=True).stdout
def cost(pattern):
    total = 0
    for line in incl.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(.*)", line)
        if m and re.search(pattern, m.group(2)): return int(m.group(1).replace(",", ""))
    return 0
def called_from(callee, caller):
    # the "< caller" line just above the "* callee" line
    lines = callers.splitlines()
    for k, line in enumerate(lines):
        if "*" in line and re.search(callee, line):
            j = k - 1
            while j >= 0 and lines[j].strip().startswith(tuple("0123456789")) and "<" in lines[j]:
                if re.search(caller, lines[j]): return int(lines[j].split()[0].replace(",", ""))
                j -= 1
    return 0
total = cost(r"PROGRAM TOTALS") or int(re.search(r"([\d,]+) \(100.0%\)\s+PROGRAM TOTALS", incl).group(1).replace(",", ""))
track = cost(r"Tracker::track\(")
targets = cost(r"FitRun::compute_targets")
linearise = cost(r"TextureTerm::linearise\(")
texture_image = cost(r"make_texture_image")
gn = cost(r"FitRun::gauss_newton_step")
stages = [
 ("decode (VideoCapture::read + FFmpeg's decoding threads)", cost(r"VideoCapture::read") + cost(r"start_thread")),
 ("grey conversion (to_gray8)", cost(r"facetrack::to_gray8")),
 ("warp into the reference frame (ReferenceFrame::warp)", cost(r"ReferenceFrame::warp")),
 ("patch channels (patch_channels)", cost(r"facetrack::patch_channels")),
 ("response maps of the Gauss-Newton steps (compute_targets)", targets),
 ("texture term (make_texture_image + TextureTerm::linearise)", texture_image + linearise),
 ("rest of Gauss-Newton (Jacobian, normal equations, prior, LDLT solve)", gn - targets - linearise),
 ("validation (the confidence's one-pixel response maps)", called_from(r"PatchExperts::response", r"Fitter::fit\(")),
 ("head pose (HeadPoseEstimator::estimate)", cost(r"HeadPoseEstimator::estimate")),
 ("face detector (FaceDetector::detect, 16 runs in 4,800 frames; 1 in 300)", cost(r"FaceDetector::detect")),
 ("CSV formatting and writing (TrackingCsvWriter::write)", cost(r"TrackingCsvWriter::write")),
]
print(f"{'stage':75s} {'M instr/frame':>14s}")
for name, c in stages: print(f"{name:75s} {c/frames/1e6:14.2f}")
print(f"{'Tracker::track (all tracking)':75s} {track/frames/1e6:14.2f}")
print(f"{'whole process incl. start-up (loading, model, cascade)':75s} {total/frames/1e6:14.2f}   total {total/1e9:.3f} G")
