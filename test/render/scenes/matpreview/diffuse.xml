<!-- matpreview's preview object: a bitmap-textured diffuse (sRGB JPEG, bilinear, repeat). -->
<bsdf type="diffuse">
    <texture type="bitmap" name="reflectance">
        <string name="filename" value="../../common/textures/wood.jpg"/>
    </texture>
</bsdf>
