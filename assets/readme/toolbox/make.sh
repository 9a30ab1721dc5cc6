#!/bin/sh
# Renders the README's toolbox pictures: run from the repository root as
#   sh assets/readme/toolbox/make.sh
# (set SHADELAB=path/to/shadelab to use a built binary).
set -e
out=assets/readme/toolbox
s=${SHADELAB:-"cargo run -q --release --"}
r() { name=$1; shift; $s render --size 320 "$@" --out "$out/$name.png"; }
d() { name=$1; shift; $s render --size 480x360 "$@" --out "$out/$name.png"; }

r spot --plane --view 90,70 --light spot:0,3,1.5:0,-1,-0.5:25:0:18@1,0.9,0.7 --light dir:-1,1,1@0.15,0.15,0.2
r viewpoint-a --model lambert --plane --view 90,60 --light dir:-1,1,0.5
r viewpoint-b --model lambert --plane --view 20,35 --light dir:-1,1,0.5
r perspective --perspective 50 --view 60,30 --light-dir -1,1,1
r ellipsoid --scale 1,0.55,1 --light-dir -1,1,1
r ellipsoid-wrong --scale 1,0.55,1 --normals model-matrix --light-dir -1,1,1
r mesh-flat --mesh ico:2 --shading flat
r mesh-gouraud --mesh uv:8 --shading gouraud
r mesh-phong --mesh uv:8 --shading phong
r mesh-no-renormalize --mesh ico:1 --no-renormalize
r lowpoly --mesh uv:12 --shading flat
r lowpoly-normal-map --mesh uv:12 --shading flat --normal-map high-poly
r bump-bumps --bump bumps --bump-strength 0.05
r bump-ridges --bump ridges
r bump-noise --bump noise
r normal-map --normal-map textures/bumps_normal.png
r texture --texture textures/checker.png
r lambert-brdf --model lambert-brdf --albedo 0.8 --light-color 3.14,3.14,3.14
r oren-nayar --model oren-nayar --albedo 0.8 --sigma 0.5 --light-dir 1,0.3,0.4 --light-color 3.14,3.14,3.14
r cook-torrance --model cook-torrance --alpha 0.3 --f0 0.9 --light-color 3.14,3.14,3.14
r ward --model ward --kd 0.2 --ks 0.6 --alpha-x 0.05 --alpha-y 0.4 --light-color 3.14,3.14,3.14
r retroreflective-headlight --model retroreflective --albedo 0.3 --retro-weight 0.6 --retro-exponent 30 --light-dir 0.05,0.05,1
r retroreflective-aside --model retroreflective --albedo 0.3 --retro-weight 0.6 --retro-exponent 30 --light-dir 1,0.3,0.6
r earth-march --earth 80
r earth-june --earth 172
r earth-december --earth 355
r cube --mesh cube --plane --view 60,40 --light point:1.5,2.5,2 --attenuation --light-color 8,8,8
d gonio-blinn-phong --diagram gonio --model blinn-phong --shininess 20 --theta-i 40
d gonio-oren-nayar --diagram gonio --model oren-nayar --sigma 0.5 --theta-i 60
d gonio-retroreflective --diagram gonio --model retroreflective --theta-i 50
d lobes --diagram lobes
d vectors --diagram vectors --theta-i 45 --theta-o 20
d cube-diagram --diagram cube
d insolation --diagram insolation
d ptm-error --diagram ptm-error --bump bumps --bump-strength 0.05
